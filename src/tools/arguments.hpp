#pragma once
// Command-line parsing shared by the tools: "--key value" options and "--flag" switches.
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "cmhanet/registration/registration.hpp"

namespace cmhanet::tools {

class Arguments {
 public:
  /// `switches` take no value; every other "--name" takes the next word.
  /// Exits with the usage text on --help or an unknown/valueless option.
  Arguments(int argc, char** argv, const std::string& usage, const std::set<std::string>& options,
            const std::set<std::string>& switches);

  /// Whether the command line gave --name. Reading a name the constructor was
  /// not given is the tool's own bug (its parser and its reads disagree, and the
  /// option could never be set): it throws std::logic_error naming it.
  bool has(const std::string& name) const;
  std::string text(const std::string& name, const std::string& fallback) const;
  std::string required(const std::string& name) const;
  /// A finite number in [min, max]; anything else ends the tool (exit 2) with a
  /// message naming the option and the accepted range.
  double number(const std::string& name, double fallback, double min = -1e300, double max = 1e300) const;
  /// A whole decimal integer in [min, max], same rules.
  int integer(const std::string& name, int fallback, int min = 0, int max = 1 << 30) const;
  /// The items of a required comma-separated list (at least one).
  std::vector<std::string> list(const std::string& name) const;
  /// A comma-separated list of at most `max_count` numbers, each under number()'s rules.
  std::vector<double> numbers(const std::string& name, const std::vector<double>& fallback, double min = -1e300,
                              double max = 1e300, size_t max_count = 16) const;
  /// The same rules for a word that is not an option's value (e.g. one item of a list).
  int integerFrom(const std::string& what, const std::string& word, int min, int max) const;
  double numberFrom(const std::string& what, const std::string& word, double min, double max) const;

  /// Ends the tool (exit 2) with the message and the usage text.
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string usage_;
  std::set<std::string> declared_;  ///< the options and switches the constructor was given
  std::map<std::string, std::string> values_;
};

/// Options every registering tool accepts (--method, --model and every entry of
/// registrationParameters() as --name-with-dashes), with their defaults; appended
/// to each tool's usage.
std::string registrationUsage();
extern const std::set<std::string> kRegistrationOptions;
extern const std::set<std::string> kRegistrationSwitches;

/// Builds RegistrationOptions from those options; a value out of its range or of
/// the wrong type ends the tool (exit 2) naming the option.
RegistrationOptions registrationOptions(const Arguments& args);

/// The table as JSON (name, group, type, default, range or choices, doc): what
/// `--parameters` prints, for scripts/parameters_doc.py and its test.
std::string registrationParametersJson();

/// Runs a tool's body; bad input or an unusable model ends it with the message
/// and exit code 2 instead of an uncaught exception.
int runGuarded(const std::function<int()>& body);

/// A file the tool writes for option --`option`; throws InputError when it cannot.
std::ofstream openOutput(const std::string& path, const std::string& option);
/// Writes `text` to `path` and checks that it all went (InputError otherwise).
void writeText(const std::string& path, const std::string& text, const std::string& option);

/// Merges option sets (tool-specific + shared).
std::set<std::string> merged(std::set<std::string> a, const std::set<std::string>& b);

}  // namespace cmhanet::tools
