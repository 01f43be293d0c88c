#include "cmhanet/core/parameter_table.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmhanet/core/errors.hpp"

namespace cmhanet {

namespace {

std::string number(double v) {
  std::ostringstream out;
  out << std::setprecision(12) << v;
  std::string text = out.str();
  // A whole double still reads as a double in YAML and on the command line.
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

std::string range(const ParameterSpec& spec) {
  const bool bounded = !std::isinf(spec.min) && !std::isinf(spec.max);
  return (bounded ? "must be in " : "must be ") + acceptedText(spec);
}

std::string inRange(const ParameterSpec& spec, double v) {
  return std::isfinite(v) && v >= spec.min && v <= spec.max ? std::string() : range(spec);
}

const char* typeName(const ParameterValue& v) {
  static const char* names[] = {"a flag (true or false)", "a whole number", "a number", "a string",
                                "a list of numbers"};
  return names[v.index()];
}

double parseNumber(const std::string& word, const std::string& what) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(word.c_str(), &end);
  if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE || !std::isfinite(value))
    throw InputError(what, "expects a number, got '" + word + "'");
  return value;
}

}  // namespace

double widened(float v) { return std::stod(std::to_string(v)); }

std::string acceptedText(const ParameterSpec& spec) {
  std::ostringstream out;
  out << std::setprecision(12);
  if (!spec.rule_text.empty()) {
    out << spec.rule_text;
  } else if (!spec.choices.empty()) {
    for (size_t k = 0; k < spec.choices.size(); ++k) out << (k ? " | " : "") << spec.choices[k];
  } else if (std::holds_alternative<bool>(spec.fallback) || std::holds_alternative<std::string>(spec.fallback)) {
    return "";
  } else if (std::isinf(spec.max)) {
    out << ">= " << spec.min;
  } else if (std::isinf(spec.min)) {
    out << "<= " << spec.max;
  } else {
    out << "[" << spec.min << ", " << spec.max << "]";
  }
  return out.str();
}

std::string cliName(const std::string& name) {
  std::string out = name;
  std::replace(out.begin(), out.end(), '_', '-');
  return out;
}

std::string parameterProblem(const ParameterSpec& spec, const ParameterValue& value) {
  if (value.index() != spec.fallback.index()) return std::string("expected ") + typeName(spec.fallback);
  if (spec.rule) return spec.rule(value);
  if (const int* i = std::get_if<int>(&value)) return inRange(spec, *i);
  if (const double* d = std::get_if<double>(&value)) return inRange(spec, *d);
  if (const std::string* s = std::get_if<std::string>(&value)) {
    if (spec.choices.empty() || std::count(spec.choices.begin(), spec.choices.end(), *s)) return "";
    return "must be one of " + acceptedText(spec);
  }
  if (const auto* list = std::get_if<std::vector<double>>(&value)) {
    if (list->size() < spec.min_count || list->size() > spec.max_count)
      return "needs " + std::to_string(spec.min_count) + " to " + std::to_string(spec.max_count) + " values";
    for (double v : *list)
      if (const std::string why = inRange(spec, v); !why.empty()) return "each value " + why;
  }
  return "";
}

std::string toText(const ParameterValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const int* i = std::get_if<int>(&value)) return std::to_string(*i);
  if (const double* d = std::get_if<double>(&value)) return number(*d);
  if (const std::string* s = std::get_if<std::string>(&value)) return *s;
  std::string out = "[";
  for (double v : std::get<std::vector<double>>(value)) out += (out.size() > 1 ? ", " : "") + number(v);
  return out + "]";
}

ParameterValue fromText(const ParameterSpec& spec, const std::string& text) {
  const std::string what = "--" + cliName(spec.name);
  ParameterValue value;
  switch (spec.fallback.index()) {
    case 0:
      if (text == "true" || text == "1")
        value = true;
      else if (text == "false" || text == "0")
        value = false;
      else
        throw InputError(what, "expects true or false, got '" + text + "'");
      break;
    case 1: {
      const double v = parseNumber(text, what);
      if (v != std::floor(v) || std::abs(v) > 2e9) throw InputError(what, "expects a whole number, got '" + text + "'");
      value = static_cast<int>(v);
      break;
    }
    case 2:
      value = parseNumber(text, what);
      break;
    case 3:
      value = text;
      break;
    default: {
      std::vector<double> list;
      std::stringstream words(text);
      for (std::string word; std::getline(words, word, ',');) list.push_back(parseNumber(word, what));
      value = list;
    }
  }
  if (const std::string why = parameterProblem(spec, value); !why.empty())
    throw InputError(what, why + ", got " + text);
  return value;
}

std::string parametersJson(const std::vector<const ParameterSpec*>& specs, bool with_cli) {
  static const char* types[] = {"bool", "int", "double", "string", "list"};
  nlohmann::json table = nlohmann::json::array();
  for (const ParameterSpec* p : specs) {
    nlohmann::json entry{{"name", p->name},
                         {"group", p->group},
                         {"type", types[p->fallback.index()]},
                         {"default", toText(p->fallback)},
                         {"doc", p->doc}};
    if (with_cli) entry["cli"] = "--" + cliName(p->name);
    if (!p->rule_text.empty()) entry["accepted"] = p->rule_text;
    if (!p->choices.empty()) entry["choices"] = p->choices;
    if (std::holds_alternative<int>(p->fallback) || std::holds_alternative<double>(p->fallback) ||
        std::holds_alternative<std::vector<double>>(p->fallback)) {
      entry["min"] = p->min;
      entry["max"] = p->max;
    }
    table.push_back(entry);
  }
  return table.dump(1);
}

}  // namespace cmhanet
