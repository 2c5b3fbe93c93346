// Options described once: each option struct lists its fields in one VisitFields, and its Load,
// Save, operator== and the list of its keys all come from that list.
//
//   struct FooOptions {
//     double x = 1.0;
//     Mode mode = Mode::kA;
//     BarOptions bar;
//     // The one list of fields (YAML key, member). Self is FooOptions or const FooOptions.
//     template <class Self, class V>
//     static void VisitFields(Self& o, V& v) {
//       v("x", &o.x);                                  // bool, int, double, std::string
//       v.Enum("mode", &o.mode, ParseMode, ToString);  // ParseMode throws ConfigError on bad text
//       v.Block("bar", &o.bar);                        // nested map: BarOptions::Load reads it
//     }
//     std::string Check() const;                          // ranges and combinations: hand-written
//     void Load(const ConfigNode& n) { LoadFields(n, this); /* + Check() where wanted */ }
//     void Save(YAML::Node& n) const { SaveFields(*this, n); }
//     bool operator==(const FooOptions& o) const { return FieldsEqual(*this, o); }
//   };
//
// Keys missing from the YAML keep the struct's defaults; keys not in the list are an error
// (ConfigNode::CheckNoUnknownKeys); wrong types give ConfigNode::Get's "file: key 'a.b': ..." error.
#pragma once
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/error.h"

namespace dkvins {

template <class S, class V>
void VisitOptionFields(S& options, V& visitor) {
  std::remove_const_t<S>::VisitFields(options, visitor);
}

// Reads the listed keys present in a map; a nested block is read by the block's own Load (which
// runs that struct's own checks).
class FieldLoader {
 public:
  explicit FieldLoader(const ConfigNode& n) : n_(n) {}

  template <class T>
  void operator()(const char* key, T* field) {
    n_.Get(key, field);
  }
  template <class E>
  void Enum(const char* key, E* field, E (*parse)(const std::string&), std::string (*print)(E)) {
    std::string text = print(*field);
    if (!n_.Get(key, &text)) return;
    try {
      *field = parse(text);
    } catch (const ConfigError& e) {
      n_.Fail(key, e.what());  // "file: key 'a.mode': <what parse said>"
    }
  }
  template <class S>
  void Block(const char* key, S* block) {
    if (n_.Has(key)) block->Load(n_.Child(key));
  }

 private:
  const ConfigNode& n_;
};

// Reads every listed field present in n into *options, then rejects keys that are not listed.
template <class S>
void LoadFields(const ConfigNode& n, S* options) {
  FieldLoader loader(n);
  VisitOptionFields(*options, loader);
  n.CheckNoUnknownKeys();
}

// Writes every listed field (enums as their names, blocks as nested maps).
class FieldSaver {
 public:
  explicit FieldSaver(YAML::Node& n) : n_(n) {}

  template <class T>
  void operator()(const char* key, const T* field) {
    n_[key] = *field;
  }
  template <class E>
  void Enum(const char* key, const E* field, E (*)(const std::string&), std::string (*print)(E)) {
    n_[key] = print(*field);
  }
  template <class S>
  void Block(const char* key, const S* block);

 private:
  YAML::Node& n_;
};

template <class S>
void SaveFields(const S& options, YAML::Node& n) {
  FieldSaver saver(n);
  VisitOptionFields(options, saver);
}

template <class S>
void FieldSaver::Block(const char* key, const S* block) {
  YAML::Node child;
  SaveFields(*block, child);
  n_[key] = child;
}

// Every field of a struct in listing order, nested blocks flattened: its dotted key
// ("preintegration.max_gyro_norm"), its address and how two values of its type compare.
class FieldList {
 public:
  struct Field {
    std::string key;
    const void* address;
    bool (*equal)(const void* a, const void* b);  // a, b: fields of this one's type
  };

  template <class T>
  void operator()(const char* key, const T* field) {
    Add(key, field);
  }
  template <class E>
  void Enum(const char* key, const E* field, E (*)(const std::string&), std::string (*)(E)) {
    Add(key, field);
  }
  template <class S>
  void Block(const char* key, const S* block) {
    const std::string outer = prefix_;
    prefix_ += std::string(key) + ".";
    VisitOptionFields(*block, *this);
    prefix_ = outer;
  }

  const std::vector<Field>& fields() const { return fields_; }

 private:
  template <class T>
  static bool Equal(const void* a, const void* b) {
    return *static_cast<const T*>(a) == *static_cast<const T*>(b);
  }
  template <class T>
  void Add(const char* key, const T* field) {
    fields_.push_back({prefix_ + key, field, &Equal<T>});
  }

  std::string prefix_;
  std::vector<Field> fields_;
};

template <class S>
std::vector<FieldList::Field> ListFields(const S& options) {
  FieldList list;
  VisitOptionFields(options, list);
  return list.fields();
}

// Field-by-field equality over the whole list (nested blocks included).
template <class S>
bool FieldsEqual(const S& a, const S& b) {
  const std::vector<FieldList::Field> fa = ListFields(a), fb = ListFields(b);
  if (fa.size() != fb.size()) return false;  // same struct, same list: cannot differ
  for (std::size_t i = 0; i < fa.size(); ++i)
    if (!fa[i].equal(fa[i].address, fb[i].address)) return false;
  return true;
}

// The dotted keys a struct knows, in listing order.
template <class S>
std::vector<std::string> FieldKeys() {
  const S defaults{};
  std::vector<std::string> keys;
  for (const FieldList::Field& f : ListFields(defaults)) keys.push_back(f.key);
  return keys;
}

}  // namespace dkvins
