// MPI for a simulator's sweeps: start and finish, and the ranks' results gathered on rank 0.
#include "mpi_ranks.hpp"

#include <mpi.h>

namespace elsim {

namespace {

void start(int& rank, int& size) {
  MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
}

void finish() { MPI_Finalize(); }

std::vector<std::vector<char>> gather(const std::vector<char>& mine, int rank, int size) {
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<char> all;
  if (rank == 0) {
    int at = 0;
    for (int r = 0; r < size; ++r) {
      offsets[static_cast<std::size_t>(r)] = at;
      at += counts[static_cast<std::size_t>(r)];
    }
    all.resize(static_cast<std::size_t>(at));
  }
  MPI_Gatherv(mine.data(), count, MPI_CHAR, all.data(), counts.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<std::vector<char>> out;
  if (rank != 0) return out;
  for (int r = 0; r < size; ++r) {
    const auto begin = all.begin() + offsets[static_cast<std::size_t>(r)];
    out.emplace_back(begin, begin + counts[static_cast<std::size_t>(r)]);
  }
  return out;
}

}  // namespace

const rank_transport& mpi_rank_transport() {
  static const rank_transport t{start, finish, gather};
  return t;
}

}  // namespace elsim
