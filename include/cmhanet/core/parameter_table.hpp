#pragma once
// One definition per parameter: its name, type, default, range and meaning,
// bound to the field it sets. The ROS node reads ~name, the tools --name (with
// '-' for '_'), config/cmhanet.yaml and doc/parameters.md are checked against it
// (test/python/test_parameters_doc.py): no surface keeps a default or a range of
// its own. After rtabmap's Parameters.h.
#include <functional>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace cmhanet {

using ParameterValue = std::variant<bool, int, double, std::string, std::vector<double>>;

struct ParameterSpec {
  std::string name;   ///< snake_case: ~name in the node; --name-with-dashes in the tools
  std::string group;  ///< for the documentation
  std::string doc;
  ParameterValue fallback;  ///< the default
  /// Numbers, and each entry of a list: the accepted range.
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  ///< strings: the accepted values (empty: any)
  size_t min_count = 1;              ///< lists: at least this many entries
  size_t max_count = 16;             ///< lists: at most this many entries
  /// A rule beyond type and range ("" when the value keeps it), e.g. a tf frame
  /// name's syntax, and how acceptedText writes it.
  std::function<std::string(const ParameterValue&)> rule;
  std::string rule_text;
};

/// "" when `value` is of the spec's type and within its range or choices, else
/// why not ("must be in [0, 1]").
std::string parameterProblem(const ParameterSpec& spec, const ParameterValue& value);
/// The value as a command line or YAML writes it: true, 3, 0.05, lgr, [0.05, 0.02].
std::string toText(const ParameterValue& value);
/// `text` read as a value of the spec's type (true/false/1/0 for a flag, a
/// comma-separated list); throws InputError naming --<cli name> when it is not one.
ParameterValue fromText(const ParameterSpec& spec, const std::string& text);
/// What the spec accepts, as its messages and the tools' help write it: "auto | lgr",
/// "[0, 1]", ">= 0"; "" for a flag or a free string.
std::string acceptedText(const ParameterSpec& spec);
/// The tools' spelling: --min-overlap for min_overlap.
std::string cliName(const std::string& name);
/// The specs as a JSON array (name, group, type, default, doc, choices or
/// min/max, and the tools' option when `with_cli`): what `--parameters` prints.
std::string parametersJson(const std::vector<const ParameterSpec*>& specs, bool with_cli);

/// A parameter of `Options`, bound to the field it reads and writes.
template <typename Options>
struct Parameter : ParameterSpec {
  std::function<ParameterValue(const Options&)> get;
  std::function<void(Options&, const ParameterValue&)> set;
};

/// A float field as the double its decimal text means (0.05f reads 0.05, not 0.0500000007).
double widened(float v);
template <typename T>
T widened(T v) {
  return v;
}

/// The parameter of type T (bool, int, double, string, list) that `field(options)`
/// returns a reference to (a float, size_t, ... field converts); its default is
/// that field's in a default-made Options.
template <typename T, typename Options, typename Field>
Parameter<Options> boundParameter(std::string name, std::string group, std::string doc, Field field,
                                  double min = -std::numeric_limits<double>::infinity(),
                                  double max = std::numeric_limits<double>::infinity()) {
  Parameter<Options> e;
  e.name = std::move(name);
  e.group = std::move(group);
  e.doc = std::move(doc);
  e.min = min;
  e.max = max;
  e.get = [field](const Options& o) { return ParameterValue(T(widened(field(const_cast<Options&>(o))))); };
  e.set = [field](Options& o, const ParameterValue& v) {
    field(o) = static_cast<std::remove_reference_t<decltype(field(o))>>(std::get<T>(v));
  };
  e.fallback = e.get(Options{});
  return e;
}

}  // namespace cmhanet
