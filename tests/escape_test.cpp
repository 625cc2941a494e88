// The escaping functions (escape.hpp), each checked by the language it writes into: gnuplot
// prints the string it read, the C++ compiler compiles the literal and the comment, sh echoes the
// quoted word, Python's json module reads the JSON string back, and the worksheets' HTML
// converter turns escaped Markdown into the text itself. Hostile strings: newlines, quotes,
// backslashes, markup, command substitutions, control characters.

#include "escape.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "html.hpp"
#include "process_support.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using elgen::testing::read_text;
using ::testing::HasSubstr;
using ::testing::Not;

// This process's scratch directories, under one root removed when the process exits.
const fs::path& scratch_root() {
  static const struct root {
    fs::path path = fs::temp_directory_path() / ("elgen_escape_test_" + std::to_string(::getpid()));
    ~root() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } r;
  return r.path;
}

fs::path scratch(const std::string& name) {
  const fs::path dir = scratch_root() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Strings someone might put into a title to break out of where it is written.
const std::vector<std::string>& hostile_strings() {
  static const std::vector<std::string> strings = {
      "plain title",
      "angle\nsystem \"touch MARKER\" #",
      "it's a 'quote' and a \"double\" one",
      "back\\slash at the end\\",
      "`touch MARKER` and $(touch MARKER) and @macro",
      "<script>alert(1)</script> & <b>bold</b>",
      "line\r\nwith CR, tab\tand bell\a and escape \x1b[31m red",
      "<details><script>alert(2)</script>",
      "[x](javascript:alert(3)) ![y](data:text/html,z)",
      "*bold* _under_ #hash |pipe| $math$ !bang",
      "``` fence ``` and ``two`` `one`",
      "`starts with a backquote",
      "ends with a backquote`",
      "tri?\?/graph and ?\?= more",
      "-- comment --> end --",
      "% percent & amp # hash _ under { brace } ~ tilde ^ caret",
      "unicode: θ̇ ≤ 3 — fine",
      "a\\|b || c",
      "",
  };
  return strings;
}

// What the reader of a one-line form sees: control characters as spaces.
std::string one_line(const std::string& s) { return elgen::plain_line(s); }

std::string unique_marker(const fs::path& dir) { return (dir / "MARKER").string(); }

std::string with_marker(std::string s, const std::string& marker) {
  for (std::size_t at = s.find("MARKER"); at != std::string::npos; at = s.find("MARKER", at + marker.size()))
    s.replace(at, 6, marker);
  return s;
}

TEST(escape, gnuplot_reads_back_every_string_and_runs_none_of_it) {
  if (process_support::run("command -v gnuplot").status != 0) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("gnuplot");
  const std::string marker = unique_marker(dir);
  std::ofstream script(dir / "read.gp", std::ios::binary);
  for (const auto& raw : hostile_strings()) {
    const std::string s = with_marker(raw, marker);
    // Both as a plain string and as enhanced text (a title), the way the worksheets write them.
    script << "set title " << elgen::gnuplot_enhanced_string(s) << "\n";
    script << "x = " << elgen::gnuplot_string(s) << "\nprint '<' . x . '>'\n";
  }
  script.close();
  const auto r = process_support::run("cd " + elgen::shell_quote(dir.string()) + " && gnuplot read.gp");
  ASSERT_EQ(r.status, 0) << r.output;
  std::string expected;
  for (const auto& raw : hostile_strings()) expected += "<" + one_line(with_marker(raw, marker)) + ">\n";
  EXPECT_EQ(r.output, expected);
  EXPECT_FALSE(fs::exists(marker)) << "a string ran a command";
}

TEST(escape, enhanced_text_markup_is_escaped) {
  EXPECT_EQ(elgen::gnuplot_enhanced_string("E_0^2 {a} @b &c ~d"), "'E\\_0\\^2 \\{a\\} \\@b \\&c \\~d'");
  EXPECT_EQ(elgen::gnuplot_string("a'b\nc"), "'a''b c'");
}

TEST(escape, the_cpp_compiler_reads_back_every_literal_and_no_comment_swallows_code) {
  const fs::path dir = scratch("cpp");
  std::ofstream source(dir / "read.cpp", std::ios::binary);
  source << "#include <cstdio>\nint main() {\n  int lines = 0;\n";
  for (const auto& s : hostile_strings()) {
    source << "  // " << elgen::cpp_comment_text(s) << "\n  ++lines;\n";
    source << "  std::fputs(" << elgen::cpp_string_literal(s) << ", stdout);\n  std::fputc(0, stdout);\n";
  }
  source << "  std::printf(\"%d\", lines);\n}\n";
  source.close();
  const std::string exe = (dir / "read").string();
  const auto compiled =
      process_support::run("c++ -std=c++17 -Wall -Wextra -Werror -o " + exe + " " + (dir / "read.cpp").string());
  ASSERT_EQ(compiled.status, 0) << compiled.output;
  const auto r = process_support::run(exe);
  std::string expected;
  for (const auto& s : hostile_strings()) expected += s + std::string(1, '\0');
  expected += std::to_string(hostile_strings().size());
  EXPECT_EQ(r.output, expected);
}

TEST(escape, sh_reads_back_every_quoted_word) {
  for (const auto& s : hostile_strings()) {
    if (s.find('\0') != std::string::npos) continue;
    const auto r = process_support::run("printf '%s' " + elgen::shell_quote(s));
    EXPECT_EQ(r.output, s);
  }
}

TEST(escape, python_reads_back_every_json_string) {
  if (process_support::run("command -v python3").status != 0) GTEST_SKIP() << "python3 is not installed";
  const fs::path dir = scratch("json");
  std::ofstream json(dir / "strings.json", std::ios::binary);
  json << "[";
  for (std::size_t i = 0; i < hostile_strings().size(); ++i)
    json << (i ? ",\n" : "") << elgen::json_string(hostile_strings()[i]);
  json << "]";
  json.close();
  std::ofstream script(dir / "read.py");
  script << "import json, sys\nfor s in json.load(open(sys.argv[1], encoding='utf-8')):\n"
            "    sys.stdout.buffer.write(s.encode('utf-8') + b'\\0')\n";
  script.close();
  const auto r = process_support::run("python3 " + (dir / "read.py").string() + " " + (dir / "strings.json").string());
  std::string expected;
  for (const auto& s : hostile_strings()) expected += s + std::string(1, '\0');
  EXPECT_EQ(r.output, expected);
}

TEST(escape, markdown_text_reads_back_as_itself_in_the_page) {
  for (const auto& s : hostile_strings()) {
    EXPECT_EQ(elgen::inline_html(elgen::markdown_text(s)), elgen::html_escape(one_line(s))) << s;
    EXPECT_EQ(elgen::markdown_text(s).find('\n'), std::string::npos);
  }
}

TEST(escape, a_code_span_holds_any_text_and_ends_where_it_should) {
  for (const auto& s : hostile_strings()) {
    if (s.empty()) continue;
    const std::string code = elgen::markdown_code(s);
    EXPECT_EQ(elgen::inline_html(code + " after"), "<code>" + elgen::html_escape(one_line(s)) + "</code> after") << s;
  }
  EXPECT_EQ(elgen::markdown_code("a`b"), "``a`b``");
  EXPECT_EQ(elgen::markdown_code("`x"), "`` `x ``");
}

TEST(escape, a_table_cell_keeps_its_code_and_text_whole) {
  for (const auto& s : hostile_strings()) {
    if (s.empty()) continue;
    const std::string md = "| " + elgen::markdown_table_code(s) + " | " + elgen::markdown_text(s) + " |\n";
    const std::string html = elgen::worksheet_html("t", md, {});
    const std::string shown = elgen::html_escape(one_line(s));
    const bool as_code = s.find("\\|") == std::string::npos;
    EXPECT_THAT(html, HasSubstr("<tr><th>" + (as_code ? "<code>" + shown + "</code>" : shown) + "</th><th>" + shown +
                                "</th></tr>"))
        << s;
  }
}

TEST(escape, a_code_block_holds_any_text_and_the_page_shows_it_whole) {
  for (const auto& s : hostile_strings()) {
    const std::string md = elgen::markdown_code_block(s) + "\nafter\n";
    const std::string html = elgen::worksheet_html("t", md, {});
    std::string shown;
    for (char c : s) shown += c == '\n' || c == '\t' || (static_cast<unsigned char>(c) >= 0x20 && c != 0x7f) ? c : ' ';
    if (!shown.empty() && shown.back() != '\n') shown += '\n';
    EXPECT_THAT(html, HasSubstr("<pre><code>" + elgen::html_escape(shown) + "</code></pre>\n<p>after</p>")) << s;
  }
}

// The page holds no script and no link that the converter did not write.
void expect_no_markup_from(const std::string& html) {
  const std::string body = html.substr(html.find("<main>"));
  EXPECT_THAT(body, Not(HasSubstr("<script>")));
  EXPECT_THAT(body, Not(HasSubstr("<b>")));
  EXPECT_THAT(body, Not(HasSubstr("href=\"javascript")));
  EXPECT_THAT(body, Not(HasSubstr("src=\"data")));
  EXPECT_THAT(body, Not(HasSubstr("<details><script")));
}

TEST(escape, hostile_markdown_from_a_model_never_becomes_markup) {
  for (const auto& s : hostile_strings()) {
    const std::string md = "# " + elgen::markdown_text(s) + "\n\n" + elgen::markdown_text(s) + "\n\n<!-- " +
                           elgen::html_comment_text(s) + " -->\n\n" + elgen::markdown_code(s) + "\n\n" +
                           elgen::markdown_code_block(s) + "\n![" + elgen::markdown_text(s) + "](f.svg)\n";
    expect_no_markup_from(elgen::worksheet_html(s, md, {}));
  }
}

TEST(escape, the_converter_itself_refuses_unsafe_links_and_raw_html) {
  // Lines the worksheet writer never writes, as an editor of a .md file might: still no script.
  const std::string md =
      "[x](javascript:alert(1)) [y](JavaScript:alert(1)) [z]( javascript:alert(1)) [w](java\tscript:alert(1))\n\n"
      "![i](data:image/svg+xml,<svg/onload=alert(1)>)\n\n<details><script>alert(1)</script>\n\n"
      "<details><summary><img src=x onerror=alert(1)></summary>\n\n[ok](https://example.org/a) [rel](figure.svg) "
      "[f](#top)\n";
  const std::string html = elgen::worksheet_html("t", md, {});
  expect_no_markup_from(html);
  EXPECT_THAT(html, Not(HasSubstr("<img src=x")));
  EXPECT_THAT(html, Not(HasSubstr("<svg/onload")));
  EXPECT_THAT(html, HasSubstr("<a href=\"https://example.org/a\">ok</a>"));
  EXPECT_THAT(html, HasSubstr("<a href=\"figure.svg\">rel</a>"));
  EXPECT_THAT(html, HasSubstr("<a href=\"#top\">f</a>"));
  // Found by fuzzing: 76 '#' made an <h76> element; beyond six it is a paragraph.
  const std::string deep = elgen::worksheet_html("t", std::string(76, '#') + " x\n###### six\n", {});
  EXPECT_THAT(deep, Not(HasSubstr("<h76>")));
  EXPECT_THAT(deep, HasSubstr("<h6>six</h6>"));
}

TEST(escape, link_targets) {
  for (const std::string ok :
       {"a.svg", "dir/a.csv", "#x", "https://example.org", "HTTP://x", "mailto:a@b", "a?b:c", "./x:y"})
    EXPECT_TRUE(elgen::is_safe_link_target(ok)) << ok;
  for (const std::string bad : {"javascript:alert(1)", "JAVASCRIPT:x", "data:text/html,x", "vbscript:x",
                                "file:///etc/passwd", "//evil.example/x", "java\nscript:x", "a\tb.svg"})
    EXPECT_FALSE(elgen::is_safe_link_target(bad)) << bad;
}

TEST(escape, json_in_a_script_element_cannot_end_it) {
  const std::string json = elgen::json_in_script("{\"a\": \"</script><script>alert(1)</script><!--\"}");
  EXPECT_THAT(json, Not(HasSubstr("<")));
  EXPECT_EQ(json, "{\"a\": \"\\u003c/script>\\u003cscript>alert(1)\\u003c/script>\\u003c!--\"}");
}

TEST(escape, an_html_comment_cannot_be_ended_early) {
  for (const auto& s : hostile_strings()) {
    const std::string c = elgen::html_comment_text(s);
    EXPECT_EQ(c.find("--"), std::string::npos) << s;
    EXPECT_EQ(c.find('\n'), std::string::npos) << s;
    EXPECT_TRUE(c.empty() || c.back() != '-') << s;
  }
}

TEST(escape, latex_text_has_no_special_character_left_unescaped) {
  for (const auto& s : hostile_strings()) {
    std::string t = elgen::latex_text(s);
    for (const std::string escape : {"\\textbackslash{}", "\\textasciitilde{}", "\\textasciicircum{}", "\\#", "\\$",
                                     "\\%", "\\&", "\\_", "\\{", "\\}"})
      for (std::size_t at = t.find(escape); at != std::string::npos; at = t.find(escape)) t.erase(at, escape.size());
    EXPECT_EQ(t.find_first_of("\\{}$&#^_~%\n\r"), std::string::npos) << s << " -> " << elgen::latex_text(s);
  }
  EXPECT_EQ(elgen::latex_text("a_1 & 50% {x}"), "a\\_1 \\& 50\\% \\{x\\}");
  EXPECT_EQ(elgen::latex_comment_text("title\n\\input{/etc/passwd}"), "title \\input{/etc/passwd}");
}

TEST(escape, a_plain_line_has_no_control_character) {
  EXPECT_EQ(elgen::plain_line("a\nb\x1b[31mc\rd\te"), "a b [31mc d e");
}

}  // namespace
