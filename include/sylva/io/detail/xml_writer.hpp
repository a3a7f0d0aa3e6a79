#pragma once
/// @file xml_writer.hpp
/// @brief A minimal streaming XML writer (elements with text, escaping, shortest
///        round-trip numbers, re-insertion of preserved unknown elements), enough for
///        BlocksExchange; no dependency.

#include "sylva/core/error.hpp"

#include <charconv>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

namespace sylva::io {

/// @brief An XML element a data model does not know, kept verbatim by a reader so that
///        a writer puts it back where it was (a lossless round trip).
///
/// It belongs to one model element (its *owner*, e.g. a photo) and is anchored by
/// `parent` (the path below the owner: "" = directly in it, "Pose/Rotation" = inside
/// the owner's Pose/Rotation, "Measurement[2]" = inside its third Measurement: the
/// k-th same-named sibling, k > 0, carries "[k]") and by the known sibling element it followed: `after`
/// (its name; "" = it came first) and `after_index` (which occurrence of that name,
/// 0-based). If the anchor is not written any more, the element goes at the end of its
/// parent; if the parent itself is not written, the element is dropped with it.
struct XmlUnknown {
  std::string parent;   ///< path below the owner element, "" = the owner itself
  std::string after;    ///< name of the preceding known sibling, "" = first child
  int after_index = 0;  ///< occurrence of `after` among the siblings, 0-based
  std::string xml;      ///< the element as XML text (no declaration)
};

}  // namespace sylva::io

namespace sylva::io::detail {

/// Appends `text` to `out` with &, <, >, " and ' escaped. Characters XML 1.0 forbids
/// (C0 controls other than tab, newline, carriage return) throw sylva::Error naming
/// what `what()` returns (called only then, so building the name costs nothing).
template <class What>
void xml_escape_lazy(std::string& out, const std::string& text, const What& what) {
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
          fail(what(), ": character 0x", "0123456789abcdef"[c >> 4], "0123456789abcdef"[c & 15], " cannot be written in XML");
        out += static_cast<char>(c);
    }
  }
}

/// xml_escape_lazy with a fixed name `what` for messages.
inline void xml_escape(std::string& out, const std::string& text, const std::string& what) {
  xml_escape_lazy(out, text, [&] { return what; });
}

/// Appends the shortest decimal text that reads back as the same double
/// (std::to_chars). @throws sylva::Error for NaN or infinity, naming `what()`.
template <class What>
void xml_number_lazy(std::string& out, double v, const What& what) {
  if (!std::isfinite(v)) fail(what(), ": value is not finite (", v, ")");
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// Shortest decimal text that reads back as the same double (std::to_chars).
/// @throws sylva::Error for NaN or infinity, naming `what`.
inline std::string xml_number(double v, const std::string& what) {
  std::string s;
  xml_number_lazy(s, v, [&] { return what; });
  return s;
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
    for (const auto& kv : attrs) {
      out_ += ' ';
      out_ += kv.first;
      out_ += "=\"";
      xml_escape_lazy(out_, kv.second, [&] { return name + "/@" + kv.first; });
      out_ += '"';
    }
    out_ += ">\n";
    Frame f;
    f.name = name;
    if (!frames_.empty() && frames_.back().owner >= 0) {
      const Frame& parent = frames_.back();
      f.owner = parent.owner;
      // the k-th (0-based) sibling of a name is "name[k]" in paths, the first just "name"
      int k = 0;
      for (const auto& [n, c] : parent.counts)
        if (n == name) k = c;
      const std::string step = k ? name + "[" + std::to_string(k) + "]" : name;
      f.rel = parent.rel.empty() ? step : parent.rel + "/" + step;
    }
    frames_.push_back(std::move(f));
    if (frames_.back().owner >= 0) emit(frames_.back(), "", 0);
  }
  /// Makes the element just opened the owner of `unknown` (see XmlUnknown): they are
  /// written back at their anchors while it is open. `unknown` must outlive the element.
  void attach(const std::vector<XmlUnknown>& unknown) {
    SYLVA_ASSERT(!frames_.empty());
    Frame& f = frames_.back();
    f.owns = true;
    f.rel.clear();
    f.counts.clear();
    if (unknown.empty()) {
      f.owner = -1;
      return;
    }
    owners_.push_back({&unknown, std::vector<char>(unknown.size(), 0)});
    f.owner = static_cast<int>(owners_.size()) - 1;
    emit(f, "", 0);
  }
  void close() {
    SYLVA_ASSERT(!frames_.empty());
    Frame& f = frames_.back();
    if (f.owner >= 0) {  // unknowns whose anchor was not written go at the end
      Owner& o = owners_[static_cast<std::size_t>(f.owner)];
      for (std::size_t i = 0; i < o.unknown->size(); ++i)
        if (!o.done[i] && (*o.unknown)[i].parent == f.rel) raw(o, i);
      if (f.owns) owners_.pop_back();
    }
    const std::string name = f.name;
    frames_.pop_back();
    indent();
    out_ += "</" + name + ">\n";
    child_done(name);
    if (sink_ && (out_.size() > (std::size_t{1} << 20) || frames_.empty())) flush();
  }
  /// Writes the buffered text to the sink (no-op without one).
  void flush() {
    if (!sink_) return;
    sink_->write(out_.data(), static_cast<std::streamsize>(out_.size()));
    out_.clear();
  }
  /// <name>text</name> on one line.
  void text(const std::string& name, const std::string& value) {
    open_leaf(name);
    xml_escape_lazy(out_, value, [&] { return path() + "/" + name; });
    close_leaf(name);
  }
  /// <name>number</name>, shortest round-trip text. @throws sylva::Error if not finite.
  void number(const std::string& name, double v) {
    open_leaf(name);
    xml_number_lazy(out_, v, [&] { return path() + "/" + name; });
    close_leaf(name);
  }
  void integer(const std::string& name, long long v) {
    open_leaf(name);
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, r.ptr);
    close_leaf(name);
  }
  /// <name/>.
  void empty(const std::string& name) {
    indent();
    out_ += '<' + name + "/>\n";
    child_done(name);
  }
  /// Element path of the open elements ("BlocksExchange/Block/..."), for messages.
  std::string path() const {
    std::string p;
    for (const auto& f : frames_) p += (p.empty() ? "" : "/") + f.name;
    return p;
  }
  /// The document (all elements must be closed; without a sink).
  const std::string& str() const {
    SYLVA_ASSERT(frames_.empty() && !sink_);
    return out_;
  }

private:
  struct Frame {
    std::string name;
    int owner = -1;    ///< index into owners_, -1: no unknowns to place here
    bool owns = false; ///< attach() was called on this element
    std::string rel;   ///< path below the owner
    std::vector<std::pair<std::string, int>> counts;  ///< known children written so far
  };
  struct Owner {
    const std::vector<XmlUnknown>* unknown;
    std::vector<char> done;
  };
  void indent() { out_.append(frames_.size(), '\t'); }
  void open_leaf(const std::string& name) {
    indent();
    out_ += '<';
    out_ += name;
    out_ += '>';
  }
  void close_leaf(const std::string& name) {
    out_ += "</";
    out_ += name;
    out_ += ">\n";
    child_done(name);
  }
  void raw(Owner& o, std::size_t i) {
    o.done[i] = 1;
    indent();
    out_ += (*o.unknown)[i].xml;
    out_ += '\n';
  }
  // Emits the unknowns of the frame's owner anchored after (name, index) in it.
  void emit(Frame& f, const std::string& name, int index) {
    Owner& o = owners_[static_cast<std::size_t>(f.owner)];
    for (std::size_t i = 0; i < o.unknown->size(); ++i) {
      const XmlUnknown& u = (*o.unknown)[i];
      if (!o.done[i] && u.after == name && (name.empty() || u.after_index == index) && u.parent == f.rel) raw(o, i);
    }
  }
  // A known child `name` of the current element was written.
  void child_done(const std::string& name) {
    if (frames_.empty() || frames_.back().owner < 0) return;
    Frame& f = frames_.back();
    int index = 0;
    bool found = false;
    for (auto& [n, c] : f.counts)
      if (n == name) {
        index = c++;
        found = true;
        break;
      }
    if (!found) f.counts.emplace_back(name, 1);
    emit(f, name, index);
  }
  std::ostream* sink_ = nullptr;
  std::string out_;
  std::vector<Frame> frames_;
  std::vector<Owner> owners_;
};

}  // namespace sylva::io::detail
