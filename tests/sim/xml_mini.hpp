#pragma once
// A tiny XML reader for tests (elements, attributes, text, the five entities and
// numeric character references, comments, the XML declaration): an independent
// check of sylva's BlocksExchange writer, not part of the library.
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace xml_mini {

struct Node {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attrs;
  std::string text;
  std::vector<std::unique_ptr<Node>> children;
  const Node* child(const std::string& n) const {
    for (const auto& c : children)
      if (c->name == n) return c.get();
    return nullptr;
  }
  std::vector<const Node*> all(const std::string& n) const {
    std::vector<const Node*> v;
    for (const auto& c : children)
      if (c->name == n) v.push_back(c.get());
    return v;
  }
  const Node& at(const std::string& n) const {
    const Node* c = child(n);
    if (!c) throw std::runtime_error("xml_mini: <" + name + "> has no <" + n + ">");
    return *c;
  }
  double num(const std::string& n) const { return std::strtod(at(n).text.c_str(), nullptr); }
  std::string attr(const std::string& k) const {
    for (const auto& [a, v] : attrs)
      if (a == k) return v;
    return "";
  }
};

class Parser {
public:
  explicit Parser(const std::string& s) : s_(s) {}
  std::unique_ptr<Node> parse() {
    skip_misc();
    auto root = element();
    skip_misc();
    if (p_ != s_.size()) fail("trailing content");
    return root;
  }

private:
  [[noreturn]] void fail(const std::string& why) { throw std::runtime_error("xml_mini: " + why + " at byte " + std::to_string(p_)); }
  bool starts(const char* t) const { return s_.compare(p_, std::char_traits<char>::length(t), t) == 0; }
  void ws() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\t' || s_[p_] == '\n' || s_[p_] == '\r')) ++p_;
  }
  void skip_misc() {
    for (;;) {
      ws();
      if (starts("<?")) {
        const auto e = s_.find("?>", p_);
        if (e == std::string::npos) fail("open declaration");
        p_ = e + 2;
      } else if (starts("<!--")) {
        const auto e = s_.find("-->", p_);
        if (e == std::string::npos) fail("open comment");
        p_ = e + 3;
      } else {
        return;
      }
    }
  }
  std::string name() {
    const std::size_t b = p_;
    while (p_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[p_])) || s_[p_] == '_' || s_[p_] == '-' || s_[p_] == ':' || s_[p_] == '.')) ++p_;
    if (b == p_) fail("name expected");
    return s_.substr(b, p_ - b);
  }
  std::string decode(const std::string& t) {
    std::string out;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] != '&') {
        out += t[i];
        continue;
      }
      const auto e = t.find(';', i);
      if (e == std::string::npos) fail("bad entity");
      const std::string ent = t.substr(i + 1, e - i - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (!ent.empty() && ent[0] == '#') {
        const long c = ent.size() > 1 && ent[1] == 'x' ? std::strtol(ent.c_str() + 2, nullptr, 16) : std::strtol(ent.c_str() + 1, nullptr, 10);
        if (c < 0x80) out += static_cast<char>(c);
        else fail("non-ASCII character reference");
      } else fail("unknown entity &" + ent + ";");
      i = e;
    }
    return out;
  }
  std::unique_ptr<Node> element() {
    if (p_ >= s_.size() || s_[p_] != '<') fail("'<' expected");
    ++p_;
    auto n = std::make_unique<Node>();
    n->name = name();
    for (;;) {
      ws();
      if (starts("/>")) {
        p_ += 2;
        return n;
      }
      if (p_ < s_.size() && s_[p_] == '>') {
        ++p_;
        break;
      }
      std::string k = name();
      ws();
      if (s_[p_] != '=') fail("'=' expected");
      ++p_;
      ws();
      const char q = s_[p_++];
      const auto e = s_.find(q, p_);
      if (e == std::string::npos) fail("open attribute");
      n->attrs.emplace_back(k, decode(s_.substr(p_, e - p_)));
      p_ = e + 1;
    }
    std::string text;
    for (;;) {
      if (p_ >= s_.size()) fail("unclosed <" + n->name + ">");
      if (starts("</")) {
        p_ += 2;
        if (name() != n->name) fail("mismatched </...> for <" + n->name + ">");
        ws();
        if (s_[p_] != '>') fail("'>' expected");
        ++p_;
        n->text = decode(text);
        return n;
      }
      if (starts("<!--")) {
        const auto e = s_.find("-->", p_);
        if (e == std::string::npos) fail("open comment");
        p_ = e + 3;
      } else if (s_[p_] == '<') {
        n->children.push_back(element());
      } else {
        text += s_[p_++];
      }
    }
  }
  const std::string& s_;
  std::size_t p_ = 0;
};

inline std::unique_ptr<Node> parse(const std::string& s) { return Parser(s).parse(); }

}  // namespace xml_mini
