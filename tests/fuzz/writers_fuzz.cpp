// libFuzzer target: the writers. The contract under test: text from a model file (or a .md file
// edited by hand) never becomes code, a command or markup.
//   - Arbitrary bytes through every escaping function (escape.hpp), each checked by reading it
//     back the way its language does: Markdown text and code spans through the page converter,
//     gnuplot and JSON strings and C++ literals decoded, HTML comments, LaTeX text.
//   - Arbitrary bytes as a worksheet's Markdown: the page may only hold the tags the converter
//     writes, links only to safe targets, no script.
//   - A model file that the reader accepts (two coordinates at most, to keep runs short): derived,
//     generated, reported in text, LaTeX and JSON, and written as a worksheet (Markdown and HTML,
//     no experiments) whose page passes the same check.
// A broken contract aborts (libFuzzer reports the input).
//   scripts/fuzz [SECONDS]   builds this with clang and runs it beside the reader's target
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "codegen.hpp"
#include "escape.hpp"
#include "euler_lagrange.hpp"
#include "events.hpp"
#include "files.hpp"
#include "html.hpp"
#include "model.hpp"
#include "model_error.hpp"
#include "report.hpp"
#include "worksheet.hpp"

namespace {

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "writers_fuzz: broken: %s\n", what);
  std::abort();
}

// The tags the page converter writes in the body, the attributes each may have (values in
// double quotes, which html_escape never leaves raw inside), and only safe link targets.
void check_page_body(const std::string& html) {
  static const std::map<std::string, std::set<std::string>> tags = {{"p", {}},
                                                                    {"h1", {}},
                                                                    {"h2", {}},
                                                                    {"h3", {}},
                                                                    {"h4", {}},
                                                                    {"h5", {}},
                                                                    {"h6", {}},
                                                                    {"code", {}},
                                                                    {"pre", {}},
                                                                    {"strong", {}},
                                                                    {"a", {"href"}},
                                                                    {"figure", {}},
                                                                    {"img", {"src", "alt"}},
                                                                    {"figcaption", {}},
                                                                    {"table", {}},
                                                                    {"tr", {}},
                                                                    {"th", {}},
                                                                    {"td", {}},
                                                                    {"div", {"class"}},
                                                                    {"span", {"class"}},
                                                                    {"details", {}},
                                                                    {"summary", {}},
                                                                    {"main", {}},
                                                                    {"body", {}},
                                                                    {"html", {}}};
  const auto start = html.find("<main>");
  require(start != std::string::npos, "the page has a <main>");
  for (std::size_t i = html.find('<', start); i != std::string::npos; i = html.find('<', i + 1)) {
    std::size_t k = i + 1;
    const bool closing = k < html.size() && html[k] == '/';
    if (closing) ++k;
    const std::size_t name_start = k;
    while (k < html.size() && std::isalnum(static_cast<unsigned char>(html[k]))) ++k;
    const std::string name = html.substr(name_start, k - name_start);
    const auto tag = tags.find(name);
    require(tag != tags.end(), "only the converter's tags in the body");
    while (k < html.size() && html[k] == ' ') {
      std::size_t e = ++k;
      while (e < html.size() && (std::isalpha(static_cast<unsigned char>(html[e])) || html[e] == '-')) ++e;
      const std::string attribute = html.substr(k, e - k);
      require(!closing && tag->second.count(attribute) > 0, "only the converter's attributes");
      require(html.compare(e, 2, "=\"") == 0, "a quoted attribute value");
      const std::size_t close = html.find('"', e + 2);
      require(close != std::string::npos, "the value is closed");
      std::string value = html.substr(e + 2, close - e - 2);
      for (std::size_t p = value.find("&amp;"); p != std::string::npos; p = value.find("&amp;", p + 1))
        value.replace(p, 5, "&");
      if (attribute == "href" || attribute == "src") require(elgen::is_safe_link_target(value), "a safe link target");
      k = close + 1;
    }
    require(k < html.size() && html[k] == '>', "the tag ends after its attributes");
  }
}

std::string unquote_gnuplot(const std::string& s) {
  require(s.size() >= 2 && s.front() == '\'' && s.back() == '\'', "a gnuplot string is quoted");
  std::string out;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    require(static_cast<unsigned char>(s[i]) >= 0x20 && s[i] != 0x7f, "no control character in a gnuplot string");
    if (s[i] == '\'') {
      require(i + 2 < s.size() && s[i + 1] == '\'', "a quote inside is doubled");
      ++i;
    }
    out += s[i];
  }
  return out;
}

// The C++ literal's bytes, decoding the escapes cpp_string_literal writes.
std::string decode_cpp(const std::string& s) {
  require(s.size() >= 2 && s.front() == '"' && s.back() == '"', "a C++ literal is quoted");
  std::string out;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    const char c = s[i];
    require(c != '"' && c != '\n' && (static_cast<unsigned char>(c) >= 0x20 && c != 0x7f), "nothing raw that ends it");
    if (c != '\\') {
      out += c;
      continue;
    }
    const char e = s[++i];
    if (e == 'n')
      out += '\n';
    else if (e >= '0' && e <= '7') {
      out += static_cast<char>((e - '0') * 64 + (s[i + 1] - '0') * 8 + (s[i + 2] - '0'));
      i += 2;
    } else {
      out += e;
    }
  }
  return out;
}

void check_escapers(const std::string& s) {
  const std::string line = elgen::plain_line(s);
  require(elgen::inline_html(elgen::markdown_text(s)) == elgen::html_escape(line), "Markdown text reads back");
  if (!s.empty())
    require(elgen::inline_html(elgen::markdown_code(s) + " x") == "<code>" + elgen::html_escape(line) + "</code> x",
            "a code span reads back");
  require(unquote_gnuplot(elgen::gnuplot_string(s)) == line, "a gnuplot string reads back");
  require(decode_cpp(elgen::cpp_string_literal(s)) == s, "a C++ literal reads back");
  const std::string comment = elgen::cpp_comment_text(s);
  require(comment.find('\n') == std::string::npos && (comment.empty() || comment.back() != '\\'),
          "a // comment stays one line");
  const std::string html_comment = elgen::html_comment_text(s);
  require(html_comment.find("--") == std::string::npos, "an HTML comment cannot end early");
  std::string latex = elgen::latex_text(s);
  for (const std::string e : {"\\textbackslash{}", "\\textasciitilde{}", "\\textasciicircum{}", "\\#", "\\$", "\\%",
                              "\\&", "\\_", "\\{", "\\}"})
    for (std::size_t at = latex.find(e); at != std::string::npos; at = latex.find(e)) latex.erase(at, e.size());
  require(latex.find_first_of("\\{}$&#^_~%\n\r") == std::string::npos, "LaTeX text has no special character left");
  require(elgen::json_in_script(elgen::json_string(s)).find('<') == std::string::npos, "JSON in a script has no '<'");
  const std::string block = elgen::markdown_code_block(s) + "after\n";
  const std::string page = elgen::worksheet_html("t", block, {});
  require(page.find("</code></pre>\n<p>after</p>") != std::string::npos, "a code block ends where it should");
}

void check_model(const std::string& text) {
  elgen::model m;
  try {
    m = elgen::parse_model(text, elgen::standard_input_name);
  } catch (const elgen::model_error&) {
    return;
  }
  if (m.n() > 2 || !m.experiments.empty()) return;
  try {
    const elgen::derivation d = elgen::derive(m);
    elgen::check_mass_matrix(m, d);
    const elgen::events_derivation e = elgen::derive_events(m, d);
    (void)elgen::generate_header(m, d, e, text);
    for (auto f : {elgen::report_format::text, elgen::report_format::latex, elgen::report_format::json})
      (void)elgen::derivation_report(m, d, e, f);
    static const std::string dir = (std::filesystem::temp_directory_path() / "writers_fuzz").string();
    for (bool html : {false, true}) {
      elgen::worksheet_options options;
      options.output_dir = dir;
      options.run_experiments = false;
      options.html = html;
      const auto r = elgen::write_worksheet(m, d, e, {}, options);
      if (html)
        check_page_body(elgen::read_file(r.markdown_path));
      else
        check_page_body(elgen::worksheet_html("t", elgen::read_file(r.markdown_path), {}));
    }
  } catch (const elgen::model_error&) {
  } catch (const std::runtime_error&) {  // a derivation the model does not allow (singular M, ...)
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 3) {
    case 0:
      check_escapers(text);
      break;
    case 1:
      check_page_body(elgen::worksheet_html("t", text, {}));
      break;
    default:
      check_model(text);
      break;
  }
  return 0;
}
