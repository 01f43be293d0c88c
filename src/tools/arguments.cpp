#include "arguments.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/model/cmhanet_model.hpp"
#include "cmhanet/registration/registration_parameters.hpp"
#include "shipped_model.hpp"

namespace cmhanet::tools {

namespace {

std::set<std::string> registrationOptionNames() {
  std::set<std::string> names{"method", "model"};
  for (const auto& p : registrationParameters()) names.insert(cliName(p.name));
  return names;
}

}  // namespace

std::string registrationUsage() {
  // Every default and range comes from the parameter table, so the help cannot drift from the code.
  std::ostringstream out;
  out << "Registration options:\n"
      << "  --method M        classical (FPFH + RANSAC + ICP; default) or cmhanet (network + LGR + ICP)\n"
      << "  --model FILE      CMHANet TorchScript model (default: the shipped models/cmhanet.pt)\n";
  std::string group;
  for (const auto& p : registrationParameters()) {
    if (p.group != group) out << " " << (group = p.group) << ":\n";
    const std::string range = acceptedText(p);
    out << "  --" << cliName(p.name) << " " << toText(p.fallback) << (range.empty() ? "" : "  (" + range + ")")
        << "\n      " << p.doc << "\n";
  }
  out << "  --parameters      print this table as JSON and exit\n";
  return out.str();
}

const std::set<std::string> kRegistrationOptions = registrationOptionNames();
const std::set<std::string> kRegistrationSwitches{"parameters"};

std::string registrationParametersJson() {
  std::vector<const ParameterSpec*> specs;
  for (const auto& p : registrationParameters()) specs.push_back(&p);
  return parametersJson(specs, true);
}

int runGuarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
  } catch (const model::ModelError& e) {
    std::cerr << "error: " << e.what() << "\n";
  } catch (const std::exception& e) {  // a library's own (OpenCV, PCL, libtorch): still a message and a status
    std::cerr << "error: " << e.what() << "\n";
  }
  return 2;
}

std::ofstream openOutput(const std::string& path, const std::string& option) {
  std::ofstream out(path);
  if (!out) throw InputError("--" + option, "cannot write '" + path + "'");
  return out;
}

void writeText(const std::string& path, const std::string& text, const std::string& option) {
  std::ofstream out = openOutput(path, option);
  out << text;
  out.close();
  if (!out) throw InputError("--" + option, "writing '" + path + "' failed");
}

std::set<std::string> merged(std::set<std::string> a, const std::set<std::string>& b) {
  a.insert(b.begin(), b.end());
  return a;
}

Arguments::Arguments(int argc, char** argv, const std::string& usage, const std::set<std::string>& options,
                     const std::set<std::string>& switches)
    : usage_(usage), declared_(merged(options, switches)) {
  for (int k = 1; k < argc; ++k) {
    const std::string word = argv[k];
    if (word == "--help" || word == "-h") {
      std::cout << usage_;
      std::exit(0);
    }
    if (word.rfind("--", 0) != 0) fail("unexpected argument '" + word + "'");
    const std::string name = word.substr(2);
    if (switches.count(name)) {
      values_[name] = "1";
    } else if (options.count(name)) {
      if (k + 1 >= argc) fail("--" + name + " needs a value");
      values_[name] = argv[++k];
    } else {
      fail("unknown option --" + name);
    }
  }
}

void Arguments::fail(const std::string& message) const {
  std::cerr << "error: " << message << "\n\n" << usage_;
  std::exit(2);
}

bool Arguments::has(const std::string& name) const {
  if (!declared_.count(name)) throw std::logic_error("the tool reads --" + name + ", which its parser does not accept");
  return values_.count(name) > 0;
}

std::string Arguments::text(const std::string& name, const std::string& fallback) const {
  return has(name) ? values_.at(name) : fallback;
}

std::string Arguments::required(const std::string& name) const {
  if (!has(name)) fail("--" + name + " is required");
  return values_.at(name);
}

namespace {

std::string range(double min, double max) {
  std::ostringstream out;
  out << std::setprecision(12) << "[" << min << ", " << max << "]";
  return out.str();
}

}  // namespace

double Arguments::number(const std::string& name, double fallback, double min, double max) const {
  return has(name) ? numberFrom("--" + name, values_.at(name), min, max) : fallback;
}

double Arguments::numberFrom(const std::string& what, const std::string& word, double min, double max) const {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(word.c_str(), &end);
  if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE || !std::isfinite(value))
    fail(what + " expects a number, got '" + word + "'");
  if (value < min || value > max) fail(what + " must be in " + range(min, max) + ", got " + word);
  return value;
}

std::vector<std::string> Arguments::list(const std::string& name) const {
  std::vector<std::string> items;
  std::stringstream words(required(name));
  for (std::string word; std::getline(words, word, ',');) items.push_back(word);
  if (items.empty()) fail("--" + name + " expects a comma-separated list");
  return items;
}

std::vector<double> Arguments::numbers(const std::string& name, const std::vector<double>& fallback, double min,
                                       double max, size_t max_count) const {
  if (!has(name)) return fallback;
  const std::vector<std::string> words = list(name);
  if (words.size() > max_count)
    fail("--" + name + " takes at most " + std::to_string(max_count) + " values, got " + std::to_string(words.size()));
  std::vector<double> values;
  for (const std::string& word : words) values.push_back(numberFrom("--" + name, word, min, max));
  return values;
}

int Arguments::integerFrom(const std::string& what, const std::string& word, int min, int max) const {
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(word.c_str(), &end, 10);
  if (word.empty() || end != word.c_str() + word.size() || errno == ERANGE)
    fail(what + " expects a whole number, got '" + word + "'");
  if (value < min || value > max) fail(what + " must be in " + range(min, max) + ", got " + word);
  return static_cast<int>(value);
}

int Arguments::integer(const std::string& name, int fallback, int min, int max) const {
  return has(name) ? integerFrom("--" + name, values_.at(name), min, max) : fallback;
}

RegistrationOptions registrationOptions(const Arguments& args) {
  if (args.has("parameters")) {
    std::cout << registrationParametersJson() << "\n";
    std::exit(0);
  }
  RegistrationOptions o;
  o.method = args.text("method", o.method);
  o.model_path = args.text("model", shippedModelPath());
  for (const auto& p : registrationParameters()) {
    const std::string name = cliName(p.name);
    if (!args.has(name)) continue;
    try {
      p.set(o, fromText(p, args.text(name, "")));
    } catch (const InputError& e) {
      args.fail(e.field() + std::string(e.what()).substr(e.field().size() + 1));
    }
  }
  if (const std::string why = registrationOptionsProblem(o); !why.empty()) args.fail("--depth-min/--depth-max: " + why);
  return o;
}

}  // namespace cmhanet::tools
