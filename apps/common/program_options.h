// The command-line layer the pcl_ge_* programs share (compiled into each program, not part of the
// installed library): parsing that takes negative numbers as option values, and checks of option
// values whose messages name the option and the problem.
#pragma once

#include <boost/program_options.hpp>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace apps
{

/** \brief Exit code of a program given bad options (a usage error). */
constexpr int kUsageError = 2;

/** \brief Parses the command line into \a vm (store and notify).
 *
 * Option values may be negative numbers: after an option that takes values, tokens that read as
 * numbers ("-0.2385", "-1e-3", "-5") are its values, not short options, so `--target-near 1.017
 * 0.191 -0.2385` and `--height-min -0.1` work. Beyond boost's own checks it refuses a negative
 * number for an unsigned option (which boost would wrap round) and a floating-point value that is
 * not finite (nan, inf).
 *
 * It also ignores SIGXFSZ, so that a file-size limit makes a write fail (and the program report
 * it, its old outputs untouched) rather than killing the program.
 *
 * On failure prints "PROGRAM: message (see --help)" on stderr and returns false; the caller
 * exits with kUsageError.
 * \param[in] program the program's name, for messages
 * \param[in] argc, argv the command line
 * \param[in] options every option the program takes
 * \param[out] vm the parsed values
 * \param[in] positional positional arguments, or null for none */
bool parseCommandLine (const std::string& program, int argc, char** argv,
                       const boost::program_options::options_description& options,
                       boost::program_options::variables_map& vm,
                       const boost::program_options::positional_options_description* positional = nullptr);

/** \brief True when \a token reads entirely as a (possibly negative) decimal number. */
bool looksLikeNumber (const std::string& token);

/** \brief Checks of option values. Each check that fails keeps the first failure's message,
 * which names the option ("--resolution must be positive (got -0.01)"); fail() prints it.
 *
 * \code
 * OptionChecks check (kProgram);
 * check.positive ("resolution", resolution);
 * check.integerRange ("objects", objects, 1, 12);
 * check.integerAtLeast ("top", top, 1);
 * check.existingFile ("map", map_path);
 * check.outputDiffers ("output", output, {{"scene", scene_path}, {"map", map_path}});
 * if (!check.ok ())
 *   return check.fail ();
 * \endcode */
class OptionChecks
{
public:
  /** \brief Checks for \a program (named in the messages). */
  explicit OptionChecks (std::string program) : program_ (std::move (program)) {}

  /** \brief True while no check has failed. */
  bool ok () const { return message_.empty (); }
  /** \brief The first failure's message ("--name ..."), empty while ok(). */
  const std::string& message () const { return message_; }
  /** \brief Prints "PROGRAM: message" on stderr and returns kUsageError. */
  int fail () const;

  /** \brief Records a failure (kept only if it is the first). Returns false. */
  bool error (const std::string& message);

  /** \brief \a value is finite and > 0. */
  bool positive (const std::string& name, double value);
  /** \brief \a value is finite and ≥ 0. */
  bool nonNegative (const std::string& name, double value);
  /** \brief \a value is finite (and, when given, within [lo, hi]). */
  bool finiteRange (const std::string& name, double value,
                    double lo = -std::numeric_limits<double>::infinity (),
                    double hi = std::numeric_limits<double>::infinity ());
  /** \brief The integer \a value lies in [lo, hi]. */
  bool integerRange (const std::string& name, long long value, long long lo, long long hi);
  /** \brief The integer \a value is at least \a lo. */
  bool integerAtLeast (const std::string& name, long long value, long long lo);
  /** \brief \a values has exactly \a n entries (\a what names them, e.g. "x y z"). */
  template <typename T>
  bool count (const std::string& name, const std::vector<T>& values, std::size_t n, const std::string& what)
  {
    if (values.size () == n)
      return true;
    return error ("--" + name + " takes " + std::to_string (n) + " numbers " + what + " (got "
                  + std::to_string (values.size ()) + ")");
  }
  /** \brief Every entry of \a values is finite. */
  bool finite (const std::string& name, const std::vector<float>& values);
  /** \brief \a values is a non-zero finite vector whose norm float can hold (a direction). */
  bool nonZeroVector (const std::string& name, const std::vector<float>& values);

  /** \brief \a path names an existing regular file (an empty path is not checked). */
  bool existingFile (const std::string& name, const std::string& path);
  /** \brief \a path names an existing directory (an empty path is not checked). */
  bool existingDirectory (const std::string& name, const std::string& path);
  /** \brief \a path is an existing file or directory (an empty path is not checked). */
  bool existingPath (const std::string& name, const std::string& path);
  /** \brief The output \a path (which need not exist) is none of \a inputs, pairs of option name
   * and path, after canonicalisation (symbolic links, "..", hard links); empty paths and "-"
   * (stdout) are not checked. \a name is the output's option. */
  bool outputDiffers (const std::string& name, const std::string& path,
                      std::initializer_list<std::pair<std::string, std::string>> inputs);
  /** \brief outputDiffers() for a vector of inputs. */
  bool outputDiffers (const std::string& name, const std::string& path,
                      const std::vector<std::pair<std::string, std::string>>& inputs);

private:
  std::string program_;
  std::string message_;
};

/** \brief \a value in six significant digits (for messages). */
template <typename T>
std::string
formatValue (T value)
{
  std::ostringstream s;
  s.precision (6);
  s << value;
  return s.str ();
}

/** \brief True when \a a and \a b name the same file or directory after canonicalisation
 * (neither needs to exist). */
bool samePath (const std::string& a, const std::string& b);

} // namespace apps
} // namespace grasp_envelope
} // namespace pcl
