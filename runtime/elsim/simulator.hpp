#pragma once
// A simulator program (elsim, or one made by elgen_add_simulator for a project's models): its
// command line, runs, orbits, sweeps and model files by path, compiled once into the library
// elgen::simulator. What differs between programs is written by elgen_add_simulator into each
// program's own generated file: the models built in (shipped_models, elsim_model.hpp), the facts
// of its build below, its MPI ranks (when it has them) and main.

#include <vector>

namespace elsim {

// Where and how the program was built: the paths and flags a model file run by path is
// generated and compiled with (model_loader.hpp), and the installed layout it looks for when it
// has been moved. Null pointers are facts the program does not have.
struct build_facts {
  const char* self = nullptr;               // the program as built
  const char* elgen = nullptr;              // the elgen program
  const char* compiler = nullptr;           // the C++ compiler
  const char* flags = nullptr;              // compile flags with the build tree's include directories
  const char* base_flags = nullptr;         // the same without include directories
  const char* external_includes = nullptr;  // Eigen's include directories (space separated)
  const char* pch = nullptr;                // the precompiled runtime header (PATH.gch beside it)
  const char* version = nullptr;            // elgen's version
  const char* install_bindir = nullptr;     // the installed layout, relative to its prefix
  const char* install_includedir = nullptr;
  const char* install_datadir = nullptr;
  // A program that is a library (the Python module): where it is installed, relative to the
  // prefix; it finds itself by the address of its code rather than as the process's executable.
  const char* install_librarydir = nullptr;
};

// The MPI ranks a sweep is spread over, for a program built with MPI (mpi_ranks.cpp).
struct rank_transport {
  void (*start)(int& rank, int& size);  // MPI_Init; this rank and the number of ranks
  void (*finish)();                     // MPI_Finalize
  // Every rank's bytes on rank 0, in rank order (nothing on the other ranks).
  std::vector<std::vector<char>> (*gather)(const std::vector<char>& mine, int rank, int size);
};

// Defined in the program's generated file.
const build_facts& simulator_build_facts();
const rank_transport* simulator_ranks();  // null: built without MPI

// The program: its main returns this.
int simulator_main(int argc, char** argv);

}  // namespace elsim
