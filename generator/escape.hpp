#pragma once
// Text from a model file or a command line, written into another language: one function per
// language, called by every writer of that language, so that no such text ever becomes code, a
// command or markup. Each returns text that reads as the input in that language; what a language
// cannot hold (a newline in a one-line gnuplot string, a control character in HTML) becomes a
// space. Tested over hostile strings (tests/escape_test.cpp): newlines, quotes, backslashes, '<',
// '&', '$', backquotes, control characters.

#include <string>

#include "elgen/runtime/text.hpp"

namespace elgen {

// ---- gnuplot ------------------------------------------------------------------------------

// A gnuplot string constant in single quotes: gnuplot expands neither backquotes nor '@' macros
// inside it, and '' is a quote; a newline would end the command, so control characters become
// spaces.
std::string gnuplot_string(const std::string& text);

// The same for a string gnuplot reads as enhanced text (titles, key entries): its markup
// characters _ ^ { } @ & ~ are escaped so they print as themselves.
std::string gnuplot_enhanced_string(const std::string& text);

// ---- Markdown (the subset the worksheets use, which html.hpp turns into a page) -----------

// Running text: control characters (newlines too) become spaces, and every character that is
// Markdown or HTML syntax (\ ` * _ [ ] < > | # $ !) is backslash-escaped.
std::string markdown_text(const std::string& text);

// An inline code span: a fence of backquotes longer than any run inside (CommonMark), padded
// with spaces where the text starts or ends with a backquote; control characters become spaces.
// Empty for an empty text.
std::string markdown_code(const std::string& text);

// The same inside a table cell: '|' written \| (it would end the cell; GitHub's tables and
// html.hpp read \| as '|' inside code spans too). A text with a backslash before a '|' (which a
// code span in a cell cannot hold) is written as markdown_text.
std::string markdown_table_code(const std::string& text);

// A fenced code block of `info` (e.g. "text"): the fence longer than any run of backquotes
// inside; lines kept, other control characters (\r, ...) become spaces. Ends with a newline.
std::string markdown_code_block(const std::string& text, const std::string& info = "text");

// An HTML comment's text: control characters become spaces and "--" becomes "- -" (a comment
// cannot hold "--" and ends at "-->").
std::string html_comment_text(const std::string& text);

// ---- HTML ---------------------------------------------------------------------------------

// Text or an attribute value: & < > " ' as entities, control characters other than newline
// and tab as spaces.
std::string html_escape(const std::string& text);

// Whether a link or image target may appear in the page: a relative path, a fragment, or an
// http(s) or mailto address; never javascript:, data: or any other scheme.
bool is_safe_link_target(const std::string& target);

// JSON placed inside <script type="application/json">: "</" and "<!--" cannot end or open
// anything there ('<' written \u003c, valid JSON).
std::string json_in_script(const std::string& json);

// ---- LaTeX --------------------------------------------------------------------------------

// Text in a LaTeX document or \text{...}: # $ % & _ { } ~ ^ \ escaped, control characters as
// spaces.
std::string latex_text(const std::string& text);

// A LaTeX comment's text (after %): control characters become spaces, so it stays one line.
std::string latex_comment_text(const std::string& text);

// ---- C++ ----------------------------------------------------------------------------------

// A C++ string literal: " \ ? escaped, newline as \n, other control characters in octal.
std::string cpp_string_literal(const std::string& text);

// Text after // in a C++ comment: control characters become spaces (a newline would end the
// comment), no trailing backslash (it would continue the comment onto the next line), no
// trigraph.
std::string cpp_comment_text(const std::string& text);

// ---- JSON and text ------------------------------------------------------------------------

// A JSON string, quotes included.
std::string json_string(const std::string& text);

// Text for a terminal or a plain-text report, on one line: control characters (escape
// sequences, carriage returns, newlines) become spaces.
std::string plain_line(const std::string& text);

// ---- shell --------------------------------------------------------------------------------

// A word for sh (in single quotes): written once, in the runtime, which elsim shares.
using runtime::shell_quote;

}  // namespace elgen
