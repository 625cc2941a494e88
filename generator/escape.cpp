#include "escape.hpp"

#include <algorithm>
#include <cstdio>

namespace elgen {
namespace {

bool is_control(char c) {
  const auto byte = static_cast<unsigned char>(c);
  return byte < 0x20 || byte == 0x7f;
}

// `text` with every control character as a space.
std::string without_controls(const std::string& text) {
  std::string out = text;
  std::replace_if(out.begin(), out.end(), is_control, ' ');
  return out;
}

// The longest run of backquotes in `text`.
std::size_t longest_backquote_run(const std::string& text) {
  std::size_t longest = 0, run = 0;
  for (char c : text) {
    run = c == '`' ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  return longest;
}

}  // namespace

std::string gnuplot_string(const std::string& text) {
  std::string out = "'";
  for (char c : without_controls(text)) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string gnuplot_enhanced_string(const std::string& text) {
  std::string literal;
  for (char c : text) {
    if (std::string("_^{}@&~").find(c) != std::string::npos) literal += '\\';
    literal += c;
  }
  return gnuplot_string(literal);
}

std::string markdown_text(const std::string& text) {
  std::string out;
  for (char c : without_controls(text)) {
    if (std::string("\\`*_[]<>|#$!").find(c) != std::string::npos) out += '\\';
    out += c;
  }
  return out;
}

std::string markdown_code(const std::string& text) {
  if (text.empty()) return "";
  const std::string body = without_controls(text);
  const std::string fence(longest_backquote_run(body) + 1, '`');
  // Padded where a backquote (or a space, which the reader would take for padding) is at an end.
  // (Not a text of spaces only: the reader keeps such a span as it is.)
  const bool spaces_only = body.find_first_not_of(' ') == std::string::npos;
  const bool pad =
      !spaces_only && (body.front() == '`' || body.back() == '`' || body.front() == ' ' || body.back() == ' ');
  return fence + (pad ? " " : "") + body + (pad ? " " : "") + fence;
}

std::string markdown_table_code(const std::string& text) {
  // A backslash before a '|' cannot be written in a cell's code span (\\| reads as a backslash
  // and the end of the cell): such a text is written as text.
  if (text.find("\\|") != std::string::npos) return markdown_text(text);
  std::string body;
  for (char c : text) body += c == '|' ? std::string("\\|") : std::string(1, c);
  return markdown_code(body);
}

std::string markdown_code_block(const std::string& text, const std::string& info) {
  std::string body;
  for (char c : text) body += c == '\n' || c == '\t' || !is_control(c) ? c : ' ';
  if (!body.empty() && body.back() != '\n') body += '\n';
  const std::string fence(std::max<std::size_t>(3, longest_backquote_run(body) + 1), '`');
  return fence + plain_line(info) + "\n" + body + fence + "\n";
}

std::string html_comment_text(const std::string& text) {
  std::string out;
  for (char c : without_controls(text)) {
    if (c == '-' && !out.empty() && out.back() == '-') out += ' ';
    out += c;
  }
  if (!out.empty() && out.back() == '-') out += ' ';
  return out;
}

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c == '\n' || c == '\t' || !is_control(c) ? c : ' ';
    }
  }
  return out;
}

bool is_safe_link_target(const std::string& target) {
  // A scheme is letters, digits, + - . before the first ':' that comes before any '/', '?' or '#'.
  const auto colon = target.find(':');
  const auto path = target.find_first_of("/?#");
  if (colon == std::string::npos || (path != std::string::npos && path < colon)) {
    // Relative: but not "//host" (another site) and no control character (browsers drop them,
    // so "java\tscript:" would be a scheme to them).
    return target.rfind("//", 0) != 0 && std::none_of(target.begin(), target.end(), is_control);
  }
  std::string scheme = target.substr(0, colon);
  std::transform(scheme.begin(), scheme.end(), scheme.begin(), [](unsigned char c) { return std::tolower(c); });
  return (scheme == "http" || scheme == "https" || scheme == "mailto") &&
         std::none_of(target.begin(), target.end(), is_control);
}

std::string json_in_script(const std::string& json) {
  std::string out;
  for (char c : json) out += c == '<' ? std::string("\\u003c") : std::string(1, c);
  return out;
}

std::string latex_text(const std::string& text) {
  std::string out;
  for (char c : without_controls(text)) {
    switch (c) {
      case '\\':
        out += "\\textbackslash{}";
        break;
      case '~':
        out += "\\textasciitilde{}";
        break;
      case '^':
        out += "\\textasciicircum{}";
        break;
      case '#':
      case '$':
      case '%':
      case '&':
      case '_':
      case '{':
      case '}':
        out += '\\';
        out += c;
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string latex_comment_text(const std::string& text) { return without_controls(text); }

std::string cpp_string_literal(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\' || c == '?') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (is_control(c)) {
      const char octal[] = {'\\', static_cast<char>('0' + (byte >> 6)), static_cast<char>('0' + ((byte >> 3) & 7)),
                            static_cast<char>('0' + (byte & 7)), 0};
      out += octal;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string cpp_comment_text(const std::string& text) {
  std::string s;
  for (char c : text) {
    if (c == '?' && !s.empty() && s.back() == '?') s += ' ';  // no trigraph (??/ would be a warning)
    s += is_control(c) ? ' ' : c;
  }
  while (!s.empty() && (s.back() == '\\' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (is_control(c)) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned char>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string plain_line(const std::string& text) { return without_controls(text); }

}  // namespace elgen
