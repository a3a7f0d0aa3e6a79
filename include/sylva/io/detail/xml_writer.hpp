#pragma once
/// @file xml_writer.hpp
/// @brief A minimal streaming XML writer (elements with text, escaping, shortest
///        round-trip numbers), enough for BlocksExchange; no dependency.

#include "sylva/core/error.hpp"

#include <charconv>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

namespace sylva::io::detail {

/// Appends `text` to `out` with &, <, >, " and ' escaped. Characters XML 1.0 forbids
/// (C0 controls other than tab, newline, carriage return) throw sylva::Error naming
/// `what`.
inline void xml_escape(std::string& out, const std::string& text, const std::string& what) {
  for (unsigned char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      case '\r': out += "&#13;"; break;  // kept through XML end-of-line normalisation
      default:
        if (c < 0x20 && c != '\t' && c != '\n')
          fail(what, ": character 0x", "0123456789abcdef"[c >> 4], "0123456789abcdef"[c & 15], " cannot be written in XML");
        out += static_cast<char>(c);
    }
  }
}

/// Shortest decimal text that reads back as the same double (std::to_chars).
/// @throws sylva::Error for NaN or infinity, naming `what`.
inline std::string xml_number(double v, const std::string& what) {
  if (!std::isfinite(v)) fail(what, ": value is not finite (", v, ")");
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// Builds an indented XML document in memory, or streams it to `sink` (flushed in
/// pieces of about 1 MB, so a large document is never held whole).
class XmlWriter {
public:
  explicit XmlWriter(std::ostream* sink = nullptr) : sink_(sink) { out_ = "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"; }

  /// Opens <name attr="value"...>.
  void open(const std::string& name, const std::vector<std::pair<std::string, std::string>>& attrs = {}) {
    indent();
    out_ += '<';
    out_ += name;
    for (const auto& [k, v] : attrs) {
      out_ += ' ';
      out_ += k;
      out_ += "=\"";
      xml_escape(out_, v, name + "/@" + k);
      out_ += '"';
    }
    out_ += ">\n";
    stack_.push_back(name);
  }
  void close() {
    SYLVA_ASSERT(!stack_.empty());
    const std::string name = stack_.back();
    stack_.pop_back();
    indent();
    out_ += "</" + name + ">\n";
    if (sink_ && (out_.size() > (std::size_t{1} << 20) || stack_.empty())) flush();
  }
  /// Writes the buffered text to the sink (no-op without one).
  void flush() {
    if (!sink_) return;
    sink_->write(out_.data(), static_cast<std::streamsize>(out_.size()));
    out_.clear();
  }
  /// <name>text</name> on one line.
  void text(const std::string& name, const std::string& value) {
    indent();
    out_ += '<' + name + '>';
    xml_escape(out_, value, path() + "/" + name);
    out_ += "</" + name + ">\n";
  }
  void number(const std::string& name, double v) { text(name, xml_number(v, path() + "/" + name)); }
  void integer(const std::string& name, long long v) { text(name, std::to_string(v)); }
  /// <name/>.
  void empty(const std::string& name) {
    indent();
    out_ += '<' + name + "/>\n";
  }
  /// Element path of the open elements ("BlocksExchange/Block/..."), for messages.
  std::string path() const {
    std::string p;
    for (const auto& s : stack_) p += (p.empty() ? "" : "/") + s;
    return p;
  }
  /// The document (all elements must be closed; without a sink).
  const std::string& str() const {
    SYLVA_ASSERT(stack_.empty() && !sink_);
    return out_;
  }

private:
  void indent() { out_.append(stack_.size(), '\t'); }
  std::ostream* sink_ = nullptr;
  std::string out_;
  std::vector<std::string> stack_;
};

}  // namespace sylva::io::detail
