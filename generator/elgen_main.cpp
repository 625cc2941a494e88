// elgen: derive a model's equations and generate its C++.
//   elgen derive MODEL.toml [--format text|latex|json]
//   elgen generate MODEL.toml --output-dir DIR
//   elgen check MODEL.toml [--format text|json]
//   elgen worksheet MODEL.toml --output-dir DIR [--format markdown|html] [--simulator PROGRAM] [--no-experiments]

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "check.hpp"
#include "codegen.hpp"
#include "constraints.hpp"
#include "elgen/runtime/program.hpp"
#include "euler_lagrange.hpp"
#include "expression.hpp"
#include "files.hpp"
#include "model.hpp"
#include "model_error.hpp"
#include "printer.hpp"
#include "report.hpp"
#include "worksheet.hpp"

namespace {

std::string capture(const std::string& command) {
  std::string out;
  if (FILE* p = popen(command.c_str(), "r")) {
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    pclose(p);
  }
  return out;
}

// The simulator for worksheets: --simulator, else elsim beside this program (installed) or in
// the build tree, else elsim on PATH.
std::string find_simulator(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const auto self = std::filesystem::canonical("/proc/self/exe", ec);
  if (!ec) {
    for (const auto& candidate :
         {self.parent_path() / "elsim", self.parent_path().parent_path() / "runtime" / "elsim" / "elsim"})
      if (std::filesystem::exists(candidate)) return candidate.string();
  }
  return capture("command -v elsim 2>/dev/null").empty() ? "" : "elsim";
}

}  // namespace

int program_main(int argc, char** argv) {
  CLI::App app{"elgen " + elgen::generator_version() +
               ": derives Euler-Lagrange equations from a model file and generates C++"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "elgen " + elgen::generator_version() + " (GiNaC " + elgen::ginac_version() + ")");

  std::string model_path, format = "text", output_dir, stdin_name;
  const auto stdin_name_option = [&](CLI::App* sub) {
    sub->add_option("--stdin-name", stdin_name,
                    "with - : the file the model on standard input is (named in messages; the model's name must "
                    "equal its stem)");
  };
  CLI::App* derive = app.add_subcommand("derive", "print the derived equations");
  derive->add_option("model", model_path, "model file (TOML; - reads standard input)")->required();
  stdin_name_option(derive);
  derive->add_option("--format", format, "text, latex or json")->check(CLI::IsMember({"text", "latex", "json"}));
  std::vector<std::string> linearize_about;
  derive->add_option("--linearize", linearize_about,
                     "NAME=VALUE (repeatable): the small oscillations about that equilibrium (coordinates not named at "
                     "their initial values, velocities 0, controls at their defaults unless named)");
  bool standalone = false;
  derive->add_flag(
      "--standalone", standalone,
      "with --format latex: a whole document (\\documentclass ... \\end{document}) that pdflatex compiles");

  CLI::App* generate = app.add_subcommand("generate", "write <name>.hpp for the model");
  generate->add_option("model", model_path, "model file (TOML; - reads standard input)")->required();
  stdin_name_option(generate);
  generate->add_option("--output-dir", output_dir, "directory for <name>.hpp")->required();
  bool linearization = false;
  generate->add_flag("--linearization", linearization,
                     "also generate the Jacobians that sensitivities and periodic orbits need");
  bool relaxed = false;
  const std::string relaxed_help =
      "the model with its ropes free to go slack (<name>_relaxed: each unilateral constraint's quantity a "
      "coordinate r_<relax>, bounded by the stop taut:<name>)";
  generate->add_flag("--relaxed", relaxed, relaxed_help);
  derive->add_flag("--relaxed", relaxed, relaxed_help);

  std::string check_format = "text";
  CLI::App* check = app.add_subcommand("check", "compare the model's [[expect]] entries with the derivation");
  check->add_option("model", model_path, "model file (TOML; - reads standard input)")->required();
  stdin_name_option(check);
  check->add_option("--format", check_format, "text or json")->check(CLI::IsMember({"text", "json"}));

  std::string simulator;
  bool no_experiments = false;
  std::string worksheet_format = "markdown";
  CLI::App* worksheet = app.add_subcommand("worksheet", "write a worksheet (Markdown or HTML) with figures");
  worksheet->add_option("model", model_path, "model file (TOML)")->required();
  worksheet->add_option("--output-dir", output_dir, "directory for <name>.md (or .html) and its figures")->required();
  worksheet
      ->add_option("--format", worksheet_format, "markdown (default) or html (math by KaTeX, the mechanism animated)")
      ->check(CLI::IsMember({"markdown", "html"}));
  worksheet->add_option("--simulator", simulator,
                        "program with elsim's command line that knows the model (default: elsim)");
  worksheet->add_flag("--no-experiments", no_experiments, "do not run the [[experiment]] entries");

  CLI::App* help = app.add_subcommand("help", "print this help");
  // `elgen deriv ...`: the nearest subcommand is suggested, and every usage error exits with 2.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string given = argv[1];
    const std::vector<std::string> known = {"derive", "generate", "check", "worksheet", "help"};
    if (std::find(known.begin(), known.end(), given) == known.end()) {
      const std::string nearest = elgen::nearest_name(given, known);
      std::cerr << "elgen: unknown subcommand '" << given << "'"
                << (!nearest.empty() ? "; did you mean '" + nearest + "'?" : std::string())
                << " (elgen help lists them)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // An unknown option of the subcommand gets the nearest one suggested.
    std::vector<std::string> options;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
      if (argc > 1 && sub->get_name() == argv[1])
        for (const CLI::Option* o : sub->get_options())
          for (const auto& n : o->get_lnames()) options.push_back("--" + n);
    for (const CLI::Option* o : app.get_options())
      for (const auto& n : o->get_lnames()) options.push_back("--" + n);
    if (const std::string unknown = elgen::runtime::unknown_option(options, argc, argv); !unknown.empty()) {
      std::cerr << "elgen " << (argc > 1 ? argv[1] : "") << ": " << unknown << " (elgen " << (argc > 1 ? argv[1] : "")
                << " --help lists the options)\n";
      return 2;
    }
    const int status = app.exit(e);
    return status == 0 ? 0 : 2;
  }
  if (help->parsed()) {
    std::cout << app.get_description()
              << "\nUsage: elgen SUBCOMMAND MODEL.toml [OPTIONS]  (elgen SUBCOMMAND --help for its options)\n\n";
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
      std::cout << "  " << sub->get_name() << std::string(12 - std::min<std::size_t>(11, sub->get_name().size()), ' ')
                << sub->get_description() << "\n";
    return 0;
  }
  if (!stdin_name.empty() && model_path != "-") {
    std::cerr << "elgen: --stdin-name goes with - (the model on standard input)\n";
    return 2;
  }
  if (generate->parsed() && output_dir == "-") {
    std::cerr << "elgen generate: --output-dir - is not a directory; give one (the header is <name>.hpp in it)\n";
    return 2;
  }

  try {
    const bool from_stdin = model_path == "-";
    if (from_stdin && worksheet->parsed()) {
      std::cerr << "elgen worksheet: the model must be a file (its experiments run it), not standard input\n";
      return 2;
    }
    // The model's bytes are read once: what is derived, generated and hashed is the same text
    // (elsim hashes the bytes it passes on standard input, with --stdin-name for their file).
    const std::string model_text =
        from_stdin ? std::string(std::istreambuf_iterator<char>(std::cin), {}) : elgen::read_model_file(model_path);
    const std::string file_name =
        from_stdin ? (stdin_name.empty() ? elgen::standard_input_name : stdin_name) : model_path;
    const elgen::model file_model = elgen::parse_model(model_text, file_name);
    const elgen::model m = relaxed ? elgen::relaxed_model(file_model) : file_model;
    elgen::derive_options derive_options;
    // The generated code needs no intermediate steps, except the accelerations' closed form that
    // a constraint's force is written with.
    derive_options.steps = !generate->parsed() || !m.constraints.empty();
    const elgen::derivation d = elgen::derive(m, derive_options);
    elgen::check_mass_matrix(m, d);
    // A generated model watches its ropes (a slack event per unilateral constraint); its events
    // are derived once, for what is generated or shown.
    std::optional<elgen::model> watched;
    if (generate->parsed()) watched = elgen::with_slack_events(m, d);
    const elgen::events_derivation e = elgen::derive_events(watched ? *watched : m, d);
    if (check->parsed()) {
      if (m.expectations.empty()) {
        std::cout << m.file << ": the model file has no [[expect]] entries: nothing to check\n";
        return 0;
      }
      const auto results = elgen::check_expectations(m, d, e);
      std::cout << elgen::check_report(results, check_format == "json");
      for (const auto& r : results)
        if (r.unexpected()) return 1;
      return 0;
    }
    if (worksheet->parsed()) {
      elgen::worksheet_options options;
      options.output_dir = output_dir;
      options.model_file = model_path;
      options.run_experiments = !no_experiments;
      options.html = worksheet_format == "html";
      options.simulator = find_simulator(simulator);
      if (options.run_experiments && !m.experiments.empty() && !options.simulator.empty()) {
        // A built-in model runs by name only when it was generated from this very file; any
        // other (an edited copy, a model outside models/) runs by path: elsim compiles and
        // caches it, so a worksheet never shows a stale simulation.
        const std::string list = capture(elgen::shell_words({options.simulator, "--list"}) + " 2>/dev/null");
        const std::string hash = elgen::model_file_hash(model_text);
        bool current = false;
        std::istringstream lines(list);
        for (std::string line; std::getline(lines, line);) {
          const auto tab = line.find('\t'), last = line.rfind('\t');
          current = current || (line.substr(0, tab) == m.name && last != tab && line.substr(last + 1) == hash);
        }
        options.simulated_model = current ? m.name : std::filesystem::absolute(model_path).string();
      }
      const auto results = elgen::check_expectations(m, d, e);
      const elgen::worksheet_result r = elgen::write_worksheet(m, d, e, results, options);
      for (const auto& p : r.problems) std::cerr << model_path << ": " << p << "\n";
      std::cout << r.markdown_path << "\n";
      for (const auto& f : r.figures) std::cout << f << "\n";
      return r.problems.empty() && (options.simulator.size() || !options.run_experiments || m.experiments.empty()) ? 0
                                                                                                                   : 1;
    }
    if (derive->parsed()) {
      if (standalone && format != "latex") {
        std::cerr << "elgen derive: --standalone needs --format latex\n";
        return 2;
      }
      const auto f = format == "json" ? elgen::report_format::json
                     : format == "latex"
                         ? (standalone ? elgen::report_format::latex_document : elgen::report_format::latex)
                         : elgen::report_format::text;
      std::optional<elgen::small_oscillations> lin;
      if (!linearize_about.empty()) {
        try {
          lin = elgen::linearize(m, d, linearize_about);
        } catch (const elgen::linearization_error& err) {
          std::cerr << "elgen derive: " << model_path << ": " << err.what() << "\n";
          return 1;
        }
      }
      std::cout << elgen::derivation_report(m, d, e, f, lin ? &*lin : nullptr);
      return 0;
    }
    elgen::header_options header_options;
    header_options.linearization = linearization;
    const std::string header = elgen::generate_header(*watched, d, e, model_text, header_options);
    std::filesystem::create_directories(output_dir);
    elgen::write_file_if_changed((std::filesystem::path(output_dir) / (m.name + ".hpp")).string(), header);
    return 0;
  } catch (const elgen::model_error& e) {
    std::cerr << e.what() << "\n";
    return 1;
  } catch (const elgen::print_error& e) {
    std::cerr << (model_path != "-"    ? model_path
                  : stdin_name.empty() ? elgen::standard_input_name
                                       : stdin_name)
              << ": cannot generate C++: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << (model_path != "-"    ? model_path
                  : stdin_name.empty() ? elgen::standard_input_name
                                       : stdin_name)
              << ": " << e.what() << "\n";
    return 1;
  }
}

int main(int argc, char** argv) {
  return elgen::runtime::run_program("elgen", [&] { return program_main(argc, argv); });
}
