#pragma once
// MPI for a simulator's sweeps (elsim built with ELGEN_WITH_MPI): compiled only into programs
// that link MPI, handed to the simulator library through simulator_ranks().

#include "simulator.hpp"

namespace elsim {

const rank_transport& mpi_rank_transport();

}  // namespace elsim
