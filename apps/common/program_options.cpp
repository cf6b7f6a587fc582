#include "program_options.h"

#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <system_error>
#include <typeindex>

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace
{

// Boost's parser reads "-0.2385" after an option as the short option "-0" (and fails: "unrecognised
// option"), for vectors and scalars alike. This style parser runs before boost's own: for a
// "--name" (or "--name=v") that takes values and is followed by number tokens of which at least
// one is negative, it takes those tokens as the option's values itself. Anything else is left to
// boost unchanged, so short options (-h, -o, -n, -q) keep working and every other command line
// parses exactly as before. Why this and not a style without short options or a rewritten argv:
// the programs have short options, and a parser that knows each option's arity cannot mistake
// a positional argument or another option for a value.
class NegativeNumberParser
{
public:
  explicit NegativeNumberParser (const po::options_description& options) : options_ (&options) {}

  std::vector<po::option> operator() (std::vector<std::string>& args) const
  {
    if (args.empty ())
      return {};
    const std::string& token = args.front ();
    if (token.size () < 3 || token.compare (0, 2, "--") != 0)
      return {};
    std::string name = token.substr (2), adjacent;
    const auto eq = name.find ('=');
    const bool has_adjacent = eq != std::string::npos;
    if (has_adjacent)
    {
      adjacent = name.substr (eq + 1);
      name.erase (eq);
    }
    const po::option_description* d = nullptr;
    try
    {
      d = options_->find_nothrow (name, true);
    }
    catch (const std::exception&)
    {
      return {}; // ambiguous abbreviation: boost reports it
    }
    if (!d)
      return {};
    const unsigned max_tokens = d->semantic ()->max_tokens ();
    if (max_tokens == 0 || d->semantic ()->min_tokens () == 0)
      return {}; // switches and implicit values: never followed by values
    std::vector<std::string> values;
    if (has_adjacent)
      values.push_back (adjacent);
    bool negative = false;
    std::size_t next = 1;
    while (next < args.size () && values.size () < max_tokens && isValueToken (args[next]))
    {
      negative = negative || args[next][0] == '-';
      values.push_back (args[next++]);
    }
    if (!negative)
      return {};
    po::option opt;
    opt.string_key = name;
    opt.value = values;
    opt.original_tokens.assign (args.begin (), args.begin () + next);
    args.erase (args.begin (), args.begin () + next);
    return {opt};
  }

private:
  // Numbers, and the words boost reads as non-finite numbers, which the finiteness check then
  // refuses by name (rather than boost reading "-2" after "inf" as an option).
  static bool isValueToken (const std::string& t)
  {
    if (pcl::grasp_envelope::apps::looksLikeNumber (t))
      return true;
    std::string word = t;
    if (!word.empty () && (word[0] == '-' || word[0] == '+'))
      word.erase (0, 1);
    for (char& c : word)
      c = static_cast<char> (std::tolower (static_cast<unsigned char> (c)));
    return word == "inf" || word == "infinity" || word == "nan";
  }

  const po::options_description* options_;
};

bool
isUnsignedType (const std::type_info& t)
{
  static const std::type_index types[] = {typeid (unsigned char),
                                          typeid (unsigned short),
                                          typeid (unsigned int),
                                          typeid (unsigned long),
                                          typeid (unsigned long long),
                                          typeid (std::vector<unsigned char>),
                                          typeid (std::vector<unsigned short>),
                                          typeid (std::vector<unsigned int>),
                                          typeid (std::vector<unsigned long>),
                                          typeid (std::vector<unsigned long long>)};
  for (const auto& u : types)
    if (u == std::type_index (t))
      return true;
  return false;
}

bool
isFloatingType (const std::type_info& t)
{
  static const std::type_index types[]
    = {typeid (float), typeid (double), typeid (std::vector<float>), typeid (std::vector<double>)};
  for (const auto& u : types)
    if (u == std::type_index (t))
      return true;
  return false;
}

} // namespace

bool
pcl::grasp_envelope::apps::looksLikeNumber (const std::string& token)
{
  if (token.empty ())
    return false;
  // Decimal numbers only (no hex, no "inf"/"nan" words): a token such as "-x" stays an option.
  const std::size_t first = (token[0] == '-' || token[0] == '+') ? 1 : 0;
  if (first >= token.size ())
    return false;
  const unsigned char c1 = static_cast<unsigned char> (token[first]);
  if (!(std::isdigit (c1)
        || (c1 == '.' && first + 1 < token.size ()
            && std::isdigit (static_cast<unsigned char> (token[first + 1])))))
    return false;
  if (token.find_first_of ("xX") != std::string::npos)
    return false;
  const char* begin = token.c_str ();
  char* end = nullptr;
  errno = 0;
  std::strtod (begin, &end);
  return end == begin + token.size ();
}

bool
pcl::grasp_envelope::apps::parseCommandLine (const std::string& program, int argc, char** argv,
                                             const po::options_description& options, po::variables_map& vm,
                                             const po::positional_options_description* positional)
{
  // A file-size limit (ulimit -f) then fails a write with EFBIG, reported like a full disk,
  // instead of killing the program in the middle of a file.
  std::signal (SIGXFSZ, SIG_IGN);
  try
  {
    po::command_line_parser parser (argc, argv);
    parser.options (options).extra_style_parser (NegativeNumberParser (options));
    if (positional)
      parser.positional (*positional);
    const po::parsed_options parsed = parser.run ();
    for (const po::option& o : parsed.options)
    {
      if (o.string_key.empty () || o.unregistered)
        continue;
      const po::option_description* d = options.find_nothrow (o.string_key, false);
      const auto* typed = d ? dynamic_cast<const po::typed_value_base*> (d->semantic ().get ()) : nullptr;
      if (!typed)
        continue;
      const std::type_info& type = typed->value_type ();
      for (const std::string& v : o.value)
      {
        if (isUnsignedType (type) && !v.empty () && v[0] == '-')
          throw po::error ("--" + o.string_key + " must be a non-negative integer (got " + v + ")");
        if (isFloatingType (type))
        {
          char* end = nullptr;
          const double x = std::strtod (v.c_str (), &end);
          if (end == v.c_str () + v.size () && !v.empty () && !std::isfinite (x))
            throw po::error ("--" + o.string_key + " must be a finite number (got " + v + ")");
        }
      }
    }
    po::store (parsed, vm);
    po::notify (vm);
  }
  catch (const std::exception& e)
  {
    std::cerr << program << ": " << e.what () << " (see --help)\n";
    return false;
  }
  return true;
}

int
pcl::grasp_envelope::apps::OptionChecks::fail () const
{
  std::cerr << program_ << ": " << message_ << "\n";
  return kUsageError;
}

bool
pcl::grasp_envelope::apps::OptionChecks::error (const std::string& message)
{
  if (message_.empty ())
    message_ = message;
  return false;
}

bool
pcl::grasp_envelope::apps::OptionChecks::positive (const std::string& name, double value)
{
  if (std::isfinite (value) && value > 0.0)
    return true;
  return error ("--" + name + " must be a positive number (got " + formatValue (value) + ")");
}

bool
pcl::grasp_envelope::apps::OptionChecks::nonNegative (const std::string& name, double value)
{
  if (std::isfinite (value) && value >= 0.0)
    return true;
  return error ("--" + name + " must be zero or positive (got " + formatValue (value) + ")");
}

bool
pcl::grasp_envelope::apps::OptionChecks::finiteRange (const std::string& name, double value, double lo,
                                                      double hi)
{
  if (!std::isfinite (value))
    return error ("--" + name + " must be a finite number (got " + formatValue (value) + ")");
  if (value < lo || value > hi)
    return error ("--" + name + " must lie in [" + formatValue (lo) + ", " + formatValue (hi) + "] (got "
                  + formatValue (value) + ")");
  return true;
}

bool
pcl::grasp_envelope::apps::OptionChecks::integerRange (const std::string& name, long long value, long long lo,
                                                       long long hi)
{
  if (value >= lo && value <= hi)
    return true;
  return error ("--" + name + " must be an integer in [" + std::to_string (lo) + ", " + std::to_string (hi)
                + "] (got " + std::to_string (value) + ")");
}

bool
pcl::grasp_envelope::apps::OptionChecks::integerAtLeast (const std::string& name, long long value,
                                                         long long lo)
{
  if (value >= lo)
    return true;
  return error ("--" + name + " must be at least " + std::to_string (lo) + " (got " + std::to_string (value)
                + ")");
}

bool
pcl::grasp_envelope::apps::OptionChecks::finite (const std::string& name, const std::vector<float>& values)
{
  for (const float v : values)
    if (!std::isfinite (v))
      return error ("--" + name + " must be finite numbers (got " + formatValue (v) + ")");
  return true;
}

bool
pcl::grasp_envelope::apps::OptionChecks::nonZeroVector (const std::string& name,
                                                        const std::vector<float>& values)
{
  if (!finite (name, values))
    return false;
  double norm2 = 0.0;
  for (const float v : values)
    norm2 += static_cast<double> (v) * v;
  if (!(norm2 > 1e-12))
    return error ("--" + name + " must be a non-zero vector");
  // Programs normalise in float: a norm beyond float's range would give a zero or NaN direction.
  if (!(norm2 < 1e36))
    return error ("--" + name + " is too long to normalise (norm " + formatValue (std::sqrt (norm2))
                  + "); give a direction with components within ±1e18");
  return true;
}

bool
pcl::grasp_envelope::apps::OptionChecks::existingFile (const std::string& name, const std::string& path)
{
  if (path.empty ())
    return true;
  std::error_code ec;
  const fs::file_status s = fs::status (path, ec);
  if (!fs::exists (s))
    return error ("--" + name + ": the file " + path + " does not exist");
  if (fs::is_directory (s))
    return error ("--" + name + ": " + path + " is a directory, not a file");
  if (!fs::is_regular_file (s))
    return error ("--" + name + ": " + path + " is not a regular file");
  return true;
}

bool
pcl::grasp_envelope::apps::OptionChecks::existingDirectory (const std::string& name, const std::string& path)
{
  if (path.empty ())
    return true;
  std::error_code ec;
  const fs::file_status s = fs::status (path, ec);
  if (!fs::exists (s))
    return error ("--" + name + ": the directory " + path + " does not exist");
  if (!fs::is_directory (s))
    return error ("--" + name + ": " + path + " is a file, not a directory");
  return true;
}

bool
pcl::grasp_envelope::apps::OptionChecks::existingPath (const std::string& name, const std::string& path)
{
  if (path.empty ())
    return true;
  std::error_code ec;
  if (!fs::exists (path, ec))
    return error ("--" + name + ": " + path + " does not exist");
  return true;
}

bool
pcl::grasp_envelope::apps::samePath (const std::string& a, const std::string& b)
{
  std::error_code ec;
  if (fs::exists (a, ec) && fs::exists (b, ec))
  {
    const bool same = fs::equivalent (a, b, ec); // hard links and symbolic links
    if (!ec)
      return same;
  }
  const fs::path ca = fs::weakly_canonical (fs::absolute (a, ec), ec);
  const fs::path cb = fs::weakly_canonical (fs::absolute (b, ec), ec);
  return ca.lexically_normal () == cb.lexically_normal ();
}

bool
pcl::grasp_envelope::apps::OptionChecks::outputDiffers (
  const std::string& name, const std::string& path,
  std::initializer_list<std::pair<std::string, std::string>> inputs)
{
  return outputDiffers (name, path, std::vector<std::pair<std::string, std::string>> (inputs));
}

bool
pcl::grasp_envelope::apps::OptionChecks::outputDiffers (
  const std::string& name, const std::string& path,
  const std::vector<std::pair<std::string, std::string>>& inputs)
{
  if (path.empty () || path == "-")
    return true;
  for (const auto& [input_name, input_path] : inputs)
    if (!input_path.empty () && samePath (path, input_path))
      return error ("--" + name + " " + path + " is the input --" + input_name + " " + input_path
                    + ": writing it would overwrite the input; choose another output path");
  return true;
}
