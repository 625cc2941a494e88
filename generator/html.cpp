#include "html.hpp"

#include <filesystem>
#include <sstream>
#include <vector>

namespace elgen {
namespace {

namespace fs = std::filesystem;

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(' ');
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(' ') - a + 1);
}

// The length of the run of backquotes at `i`.
std::size_t backquote_run(const std::string& s, std::size_t i) {
  std::size_t j = i;
  while (j < s.size() && s[j] == '`') ++j;
  return j - i;
}

// The start of the next run of exactly `length` backquotes after `from` (npos if none).
std::size_t closing_backquotes(const std::string& s, std::size_t from, std::size_t length) {
  for (std::size_t i = from; i < s.size();) {
    const std::size_t run = backquote_run(s, i);
    if (run == length) return i;
    i += run ? run : 1;
  }
  return std::string::npos;
}

// The cells of a table row `| a | b |`: '|' separates cells except where escaped as \| (read as
// a '|' of the cell, inside code spans too) or inside $...$; a '$' inside a code span is code.
std::vector<std::string> table_cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string cell;
  bool math = false;
  for (std::size_t i = 1; i < row.size(); ++i) {
    const char c = row[i];
    if (c == '\\' && i + 1 < row.size()) {
      if (row[i + 1] != '|') cell += c;
      cell += row[++i];
      continue;
    }
    if (c == '`' && !math) {
      const std::size_t run = backquote_run(row, i), end = closing_backquotes(row, i + run, run);
      if (end != std::string::npos) {
        for (std::size_t j = i; j < end + run; ++j) {
          if (row[j] == '\\' && j + 1 < end && row[j + 1] == '|') continue;
          cell += row[j];
        }
        i = end + run - 1;
        continue;
      }
    }
    if (c == '$') math = !math;
    if (c == '|' && !math) {
      cells.push_back(trimmed(cell));
      cell.clear();
      continue;
    }
    cell += c;
  }
  return cells;
}

// The level of a heading line ("# ..." to "###### ..."), or 0: more than six '#' are text.
std::size_t heading_level(const std::string& line) {
  std::size_t level = 0;
  while (level < line.size() && line[level] == '#') ++level;
  return level <= 6 ? level : 0;
}

// Whether `line` closes a code block opened by a fence of `length` backquotes: a line of at
// least that many backquotes and nothing else but spaces.
bool closes_fence(const std::string& line, std::size_t length) {
  const std::string t = trimmed(line);
  return t.size() >= length && t.find_first_not_of('`') == std::string::npos;
}

// The HTML of a line that opens or closes a folded part: exactly "<details>", "</details>" or
// "<details><summary>TEXT</summary>" (TEXT in the inline syntax); anything else is text.
std::string details_line(const std::string& line) {
  if (line == "<details>" || line == "</details>") return line;
  const std::string open = "<details><summary>", close = "</summary>";
  if (starts_with(line, open) && line.size() >= open.size() + close.size() &&
      line.compare(line.size() - close.size(), close.size(), close) == 0) {
    const std::string text = line.substr(open.size(), line.size() - open.size() - close.size());
    if (text.find('<') == std::string::npos) return open + inline_html(text) + close;
  }
  return "";
}

// The index of the unescaped `c` at or after `from` in `s` (npos if none).
std::size_t find_unescaped(const std::string& s, char c, std::size_t from) {
  for (std::size_t i = from; i < s.size(); ++i) {
    if (s[i] == '\\')
      ++i;
    else if (s[i] == c)
      return i;
  }
  return std::string::npos;
}

// Text in the inline syntax without its backslash escapes (for an attribute such as alt).
std::string plain_text(const std::string& markdown) {
  std::string out;
  for (std::size_t i = 0; i < markdown.size(); ++i) {
    if (markdown[i] == '\\' && i + 1 < markdown.size() &&
        std::string("\\`*_[]<>|#$!").find(markdown[i + 1]) != std::string::npos)
      ++i;
    out += markdown[i];
  }
  return out;
}

const char* page_style() {
  return R"css(
body { font-family: sans-serif; line-height: 1.45; margin: 0; background: #ffffff; color: #1a1a1a; }
main { max-width: 980px; margin: 0 auto; padding: 8px 10px 40px; }
h1 { font-size: 1.6em; } h2 { font-size: 1.35em; border-bottom: 1px solid #ddd; } h3 { font-size: 1.15em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
td, th { border: 1px solid #ccc; padding: 2px 6px; vertical-align: top; }
th { background: #f3f3f3; }
code, pre { font-family: monospace; font-size: 0.9em; }
pre { background: #f6f6f6; padding: 6px; overflow-x: auto; white-space: pre-wrap; word-break: break-all; }
img { max-width: 100%; }
.math-display { margin: 0.6em 0; overflow-x: auto; overflow-y: hidden; }
details { margin: 0.4em 0; }
.mechanism { border: 1px solid #ccc; padding: 6px; margin: 0.8em 0; max-width: 720px; }
.mechanism svg.view { width: 100%; height: auto; background: #fcfcfc; }
.mechanism .controls { display: flex; align-items: center; gap: 8px; }
.mechanism input[type=range] { flex: 1; }
.mechanism svg.marks { width: 100%; height: 14px; }
)css";
}

// The page's script: typesets the math, runs the animations, and checks itself on #selftest.
const char* page_script() {
  return R"js(
(function () {
  'use strict';
  var SVG = 'http://www.w3.org/2000/svg';
  function element(name, attributes, parent) {
    var e = document.createElementNS(SVG, name);
    for (var k in attributes) e.setAttribute(k, attributes[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function typeset() {
    var all = document.querySelectorAll('.math-inline, .math-display');
    for (var i = 0; i < all.length; ++i) {
      var e = all[i];
      e.dataset.tex = e.textContent;
      katex.render(e.textContent, e, { displayMode: e.classList.contains('math-display'), throwOnError: false, trust: false });
    }
  }
  // One animation: data = {segments, discs, t, x, z, events: [[t, name], ...]}.
  function Mechanism(root, data) {
    var n = data.t.length, points = data.x[0].length;
    var xs = [0], zs = [0];
    for (var i = 0; i < n; ++i) for (var k = 0; k < points; ++k) { xs.push(data.x[i][k]); zs.push(data.z[i][k]); }
    var lo = Math.min.apply(null, xs), hi = Math.max.apply(null, xs);
    var bottom = Math.min.apply(null, zs), top = Math.max.apply(null, zs);
    var span = Math.max(hi - lo, top - bottom, 1e-9), pad = 0.08 * span;
    var view = element('svg', { 'class': 'view', viewBox: (lo - pad) + ' ' + (-top - pad) + ' ' + (hi - lo + 2 * pad) + ' ' + (top - bottom + 2 * pad) }, root);
    var w = span / 150;
    var lines = data.segments.map(function () { return element('line', { stroke: '#1f77b4', 'stroke-width': 2 * w, 'stroke-linecap': 'round' }, view); });
    element('circle', { cx: 0, cy: 0, r: 3 * w, fill: '#444' }, view);
    var dots = [];
    for (var k = 0; k < points; ++k) {
      var disc = data.discs.indexOf(k) >= 0;
      dots.push(element('circle', { r: (disc ? 6 : 2.5) * w, fill: disc ? '#d62728' : '#1f77b4', 'class': 'point' }, view));
    }
    var controls = document.createElement('div');
    controls.className = 'controls';
    var button = document.createElement('button');
    button.textContent = 'play';
    var slider = document.createElement('input');
    slider.type = 'range'; slider.min = 0; slider.max = n - 1; slider.value = 0;
    var label = document.createElement('span');
    controls.appendChild(button); controls.appendChild(slider); controls.appendChild(label);
    root.appendChild(controls);
    var marks = element('svg', { 'class': 'marks', viewBox: '0 0 1000 14', preserveAspectRatio: 'none' }, root);
    var t0 = data.t[0], t1 = data.t[n - 1];
    (data.events || []).forEach(function (e) {
      var x = 1000 * (e[0] - t0) / Math.max(t1 - t0, 1e-300);
      var mark = element('line', { x1: x, x2: x, y1: 0, y2: 14, stroke: '#d62728', 'stroke-width': 2 }, marks);
      element('title', {}, mark).textContent = e[1] + ' at t = ' + e[0];
    });
    var frame = 0;
    function at(k, i) { return k < 0 ? [0, 0] : [data.x[i][k], data.z[i][k]]; }
    function show(i) {
      frame = i;
      data.segments.forEach(function (s, j) {
        var a = at(s[0], i), b = at(s[1], i);
        lines[j].setAttribute('x1', a[0]); lines[j].setAttribute('y1', -a[1]);
        lines[j].setAttribute('x2', b[0]); lines[j].setAttribute('y2', -b[1]);
      });
      for (var k = 0; k < points; ++k) {
        dots[k].setAttribute('cx', data.x[i][k]); dots[k].setAttribute('cy', -data.z[i][k]);
        dots[k].dataset.x = data.x[i][k]; dots[k].dataset.z = data.z[i][k];
      }
      slider.value = i;
      label.textContent = 't = ' + data.t[i].toFixed(3);
    }
    var timer = null, started = 0, from = 0;
    function tick(now) {
      if (timer === null) return;
      var t = data.t[from] + (now - started) / 1000;
      var i = frame;
      while (i + 1 < n && data.t[i + 1] <= t) ++i;
      show(i);
      if (i + 1 >= n) { stop(); return; }
      timer = requestAnimationFrame(tick);
    }
    function stop() { if (timer !== null) cancelAnimationFrame(timer); timer = null; button.textContent = 'play'; }
    button.addEventListener('click', function () {
      if (timer !== null) { stop(); return; }
      if (frame + 1 >= n) show(0);
      from = frame; started = performance.now(); button.textContent = 'pause';
      timer = requestAnimationFrame(tick);
    });
    slider.addEventListener('input', function () { stop(); show(Number(slider.value)); });
    show(0);
    // For the self-test: the frame nearest to time t, and the drawn positions.
    root.elgen = {
      frames: n,
      time: function () { return data.t[frame]; },
      showFrame: show,
      drawn: function () {
        return dots.map(function (d) { return [Number(d.dataset.x), Number(d.dataset.z)]; });
      }
    };
  }
  function selftest() {
    var wide = 0, wide_tex = [], all = document.querySelectorAll('.math-display');
    for (var i = 0; i < all.length; ++i)
      if (all[i].scrollWidth > all[i].clientWidth + 1) { ++wide; wide_tex.push(all[i].dataset.tex.slice(0, 160)); }
    var result = {
      math: document.querySelectorAll('.katex').length,
      katex_errors: document.querySelectorAll('.katex-error').length,
      wide_math: wide,
      wide_tex: wide_tex,
      page_overflow: document.documentElement.scrollWidth - window.innerWidth,
      mechanisms: []
    };
    var roots = document.querySelectorAll('.mechanism');
    for (var r = 0; r < roots.length; ++r) {
      var m = roots[r].elgen, samples = [];
      [Math.floor(m.frames / 4), Math.floor(3 * m.frames / 4)].forEach(function (i) {
        m.showFrame(i);
        samples.push({ t: m.time(), drawn: m.drawn() });
      });
      result.mechanisms.push({ id: roots[r].id, samples: samples });
    }
    var pre = document.createElement('pre');
    pre.id = 'selftest';
    pre.textContent = JSON.stringify(result);
    document.body.appendChild(pre);
  }
  document.addEventListener('DOMContentLoaded', function () {
    typeset();
    var roots = document.querySelectorAll('.mechanism');
    for (var r = 0; r < roots.length; ++r)
      Mechanism(roots[r], JSON.parse(document.getElementById(roots[r].id + '-data').textContent));
    if (location.hash === '#selftest') selftest();
  });
})();
)js";
}

// The page's body from the Markdown subset.
class converter {
 public:
  explicit converter(const std::map<std::string, std::string>& mechanisms) : mechanisms_(mechanisms) {}

  std::string run(const std::string& markdown) {
    std::istringstream in(markdown);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    for (std::size_t i = 0; i < lines.size(); ++i) i = block(lines, i);
    flush_paragraph();
    return out_.str();
  }

 private:
  // Converts the block starting at line i; returns the index of its last line.
  std::size_t block(const std::vector<std::string>& lines, std::size_t i) {
    const std::string& line = lines[i];
    if (trimmed(line).empty()) {
      flush_paragraph();
      return i;
    }
    if (starts_with(line, "```")) {
      flush_paragraph();
      // The block ends at a fence at least as long as the one that opened it (CommonMark).
      const std::size_t fence =
          line.find_first_not_of('`') == std::string::npos ? line.size() : line.find_first_not_of('`');
      std::size_t j = i + 1;
      out_ << "<pre><code>";
      for (; j < lines.size() && !closes_fence(lines[j], fence); ++j) out_ << html_escape(lines[j]) << "\n";
      out_ << "</code></pre>\n";
      return j;
    }
    if (starts_with(line, "$$")) {
      flush_paragraph();
      std::string tex = line.substr(2);
      std::size_t j = i;
      while (!(tex.size() >= 2 && tex.compare(tex.size() - 2, 2, "$$") == 0) && j + 1 < lines.size())
        tex += "\n" + lines[++j];
      if (tex.size() >= 2 && tex.compare(tex.size() - 2, 2, "$$") == 0) tex.erase(tex.size() - 2);
      out_ << "<div class=\"math-display\">" << html_escape(tex) << "</div>\n";
      return j;
    }
    if (const std::size_t level = heading_level(line); level > 0) {
      flush_paragraph();
      out_ << "<h" << level << ">" << inline_html(trimmed(line.substr(level))) << "</h" << level << ">\n";
      return i;
    }
    if (starts_with(line, "<!-- mechanism: ")) {
      flush_paragraph();
      const std::string name = trimmed(line.substr(16, line.find("-->") - 16));
      const auto it = mechanisms_.find(name);
      if (it != mechanisms_.end()) {
        const std::string id = "mechanism-" + name;
        out_ << "<div class=\"mechanism\" id=\"" << html_escape(id)
             << "\"></div>\n<script type=\"application/json\" id=\"" << html_escape(id) << "-data\">"
             << json_in_script(it->second) << "</script>\n";
      }
      return i;
    }
    if (starts_with(line, "<!--")) return i;
    if (const std::string details = details_line(line); !details.empty()) {
      flush_paragraph();
      out_ << details << "\n";
      return i;
    }
    if (starts_with(line, "|")) {
      flush_paragraph();
      std::size_t j = i;
      out_ << "<table>\n";
      bool header = true;
      for (; j < lines.size() && starts_with(lines[j], "|"); ++j) {
        if (j == i + 1 && lines[j].find("---") != std::string::npos) continue;
        out_ << "<tr>";
        for (const auto& c : table_cells(lines[j]))
          out_ << (header ? "<th>" : "<td>") << inline_html(c) << (header ? "</th>" : "</td>");
        out_ << "</tr>\n";
        header = false;
      }
      out_ << "</table>\n";
      return j - 1;
    }
    paragraph_ += (paragraph_.empty() ? "" : "\n") + line;
    return i;
  }

  void flush_paragraph() {
    if (paragraph_.empty()) return;
    out_ << "<p>" << inline_html(paragraph_) << "</p>\n";
    paragraph_.clear();
  }

  const std::map<std::string, std::string>& mechanisms_;
  std::ostringstream out_;
  std::string paragraph_;
};

}  // namespace

std::string inline_html(const std::string& s) {
  std::string out;
  bool bold = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\\' && i + 1 < s.size() && std::string("\\`*_[]<>|#$!").find(s[i + 1]) != std::string::npos) {
      out += html_escape(std::string(1, s[++i]));
      continue;
    }
    if (c == '$') {
      const auto end = s.find('$', i + 1);
      if (end != std::string::npos) {
        out += "<span class=\"math-inline\">" + html_escape(s.substr(i + 1, end - i - 1)) + "</span>";
        i = end;
        continue;
      }
    }
    if (c == '`') {
      // A code span ends at the next run of as many backquotes; one space each side is padding.
      const std::size_t run = backquote_run(s, i), end = closing_backquotes(s, i + run, run);
      if (end != std::string::npos) {
        std::string code = s.substr(i + run, end - i - run);
        if (code.size() >= 2 && code.front() == ' ' && code.back() == ' ' &&
            code.find_first_not_of(' ') != std::string::npos)
          code = code.substr(1, code.size() - 2);
        out += "<code>" + html_escape(code) + "</code>";
        i = end + run - 1;
        continue;
      }
      out += std::string(run, '`');
      i += run - 1;
      continue;
    }
    if (c == '*' && i + 1 < s.size() && s[i + 1] == '*') {
      out += bold ? "</strong>" : "<strong>";
      bold = !bold;
      ++i;
      continue;
    }
    const bool image = c == '!' && i + 1 < s.size() && s[i + 1] == '[';
    if (c == '[' || image) {
      const std::size_t open = image ? i + 1 : i;
      const auto close = find_unescaped(s, ']', open + 1);
      const bool target_follows = close != std::string::npos && close + 1 < s.size() && s[close + 1] == '(';
      const auto end = target_follows ? s.find(')', close) : std::string::npos;
      if (end != std::string::npos) {
        const std::string text = s.substr(open + 1, close - open - 1), target = s.substr(close + 2, end - close - 2);
        // A target that is not a relative path or a web or mail address (javascript:, data:)
        // is left out: the text stays, as text.
        if (!is_safe_link_target(target))
          out += inline_html(text);
        else if (image)
          out += "<figure><img src=\"" + html_escape(target) + "\" alt=\"" + html_escape(plain_text(text)) +
                 "\"><figcaption>" + inline_html(text) + "</figcaption></figure>";
        else
          out += "<a href=\"" + html_escape(target) + "\">" + inline_html(text) + "</a>";
        i = end;
        continue;
      }
    }
    out += html_escape(std::string(1, c));
  }
  if (bold) out += "</strong>";
  return out;
}

std::string worksheet_html(const std::string& title, const std::string& markdown,
                           const std::map<std::string, std::string>& mechanisms) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" << html_escape(title)
    << "</title>\n<link rel=\"stylesheet\" href=\"katex/katex.min.css\">\n<script "
       "src=\"katex/katex.min.js\"></script>\n"
    << "<style>" << page_style() << "</style>\n<script>" << page_script() << "</script>\n</head>\n<body>\n<main>\n"
    << converter(mechanisms).run(markdown) << "</main>\n</body>\n</html>\n";
  return o.str();
}

std::string copy_katex(const std::string& dir, const std::string& katex_root) {
  const fs::path root(katex_root), target = fs::path(dir) / "katex";
  for (const char* f : {"katex.min.js", "katex.min.css"})
    if (!fs::exists(root / f))
      return "KaTeX is not installed (" + (root / f).string() + "; install Debian's libjs-katex)";
  std::error_code ec;
  fs::create_directories(target / "fonts", ec);
  for (const char* f : {"katex.min.js", "katex.min.css"})
    fs::copy_file(root / f, target / f, fs::copy_options::overwrite_existing, ec);
  if (ec) return "cannot copy KaTeX into " + target.string() + ": " + ec.message();
  for (const auto& entry : fs::directory_iterator(root / "fonts", ec)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".woff2" || ext == ".woff")
      fs::copy_file(entry.path(), target / "fonts" / entry.path().filename(), fs::copy_options::overwrite_existing, ec);
  }
  if (ec) return "cannot copy KaTeX's fonts into " + target.string() + ": " + ec.message();
  return "";
}

}  // namespace elgen
