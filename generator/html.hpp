#pragma once
// The HTML worksheet: the Markdown worksheet (the subset elgen writes) as one page, math typeset
// by KaTeX (Debian's libjs-katex, copied beside the page: no network), figures as images, and
// an animation of the mechanism per experiment (an SVG drawn by a small script of our own, with
// play/pause, a time slider and the events marked on it).
//
// The Markdown subset: # headings, paragraphs, $$ display math (over several lines too), $ inline
// math, `code`, **bold**, [links](...), ![images](...), backslash escapes, | tables |, ``` code
// blocks, and raw <details>/<summary> lines. A comment line <!-- mechanism: NAME --> becomes the
// animation of experiment NAME.
//
// Opened as page.html#selftest the page checks itself once typeset and writes the result as JSON
// into <pre id="selftest">: KaTeX errors, display math wider than its column, the page's
// horizontal overflow, and each animation's drawn positions at two times (for the browser test).

#include <map>
#include <string>

#include "escape.hpp"  // html_escape

namespace elgen {

// One line of the Markdown subset's inline syntax as HTML.
std::string inline_html(const std::string& markdown);

// The page. `mechanisms` maps an experiment's name to its animation data (mechanism_json).
std::string worksheet_html(const std::string& title, const std::string& markdown,
                           const std::map<std::string, std::string>& mechanisms);

// Where Debian's KaTeX is (libjs-katex), and copies what the page needs into `dir`/katex.
// Returns an empty string, or what is missing.
std::string copy_katex(const std::string& dir, const std::string& katex_root = "/usr/share/javascript/katex");

}  // namespace elgen
