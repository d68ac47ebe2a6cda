// Small file helpers shared by the library and the tools: numbers that
// round-trip (17 significant digits, docs/conventions.md), a JSON writer,
// bounded reads of input files, and output files that are checked before a
// run and written together after it (a reader never sees a half-written
// file, nor half of a run's outputs).
#ifndef BIPED_IO_H_
#define BIPED_IO_H_

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "biped/option_error.h"

namespace biped {

// %.17g: enough digits for any double to round-trip exactly.
std::string FormatDouble(double value);
// %.6g: a number in a message for people.
std::string FormatShort(double value);
// Parses the whole of `text` (no blanks, no trailing characters, no embedded
// NUL) as a finite number; subnormal values are numbers, an overflow is not.
bool ParseFiniteNumber(const std::string& text, double* value);
// The comma-separated fields of one line, as they are (no unquoting, no
// trimming); a trailing comma ends an empty last field.
std::vector<std::string> SplitCsv(const std::string& line);

// Reads a whole input file that must be a regular file (not a directory,
// FIFO or device) of at most max_bytes.  On failure returns false and sets
// *error to "<path>: <what is wrong>".
bool ReadRegularFile(const std::string& path, size_t max_bytes, std::string* contents,
                     std::string* error);

// The output files of one run.  Check() before the run refuses what could
// not be written at its end; Commit() writes every output's temporary file
// (a short name in the output's folder), then renames them all onto their
// paths, so that either every output is replaced or, when a write fails,
// none is.
class OutputFiles {
 public:
  // `name` names the output in messages (a tool passes its flag); an empty
  // path is no output.
  void Add(const std::string& name, const std::string& path);
  // The first output that cannot be written: its folder missing or not
  // writable, its path an existing directory, symlink, FIFO or device, or
  // the path of an earlier output.  OptionError::field is its name.
  std::optional<OptionError> Check() const;
  // The contents the output `name` gets at Commit().
  void Set(const std::string& name, std::string contents);
  // Returns false and sets *error ("<path>: <what>") if an output could not
  // be written; no output is replaced then.
  bool Commit(std::string* error) const;

 private:
  struct Output {
    std::string name, path, contents;
    bool set = false;
  };
  std::vector<Output> outputs_;
};

// One output through OutputFiles: `path` either keeps its old contents or
// gets all of the new ones.  Returns false and fills *error on failure.
bool WriteFileAtomically(const std::string& path, const std::string& contents,
                         std::string* error);

// Builds one JSON value as text.  Non-finite numbers are written as null (JSON
// has no NaN).  Usage:
//   JsonWriter w;
//   w.BeginObject().Key("T").Value(0.8).Key("q").Value(q).EndObject();
class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(const std::string& key);
  JsonWriter& Value(double value);
  JsonWriter& Value(int value);
  JsonWriter& Value(bool value);
  JsonWriter& Value(const char* value);
  JsonWriter& Value(const std::string& value);
  JsonWriter& Null();
  JsonWriter& Value(const std::vector<double>& values);
  // A vector is a flat array, a matrix an array of rows.
  template <typename Derived>
  JsonWriter& Value(const Eigen::MatrixBase<Derived>& m) {
    if (m.cols() == 1 || m.rows() == 1) {
      BeginArray();
      for (Eigen::Index i = 0; i < m.size(); ++i) Value(double(m(i)));
      return EndArray();
    }
    BeginArray();
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      BeginArray();
      for (Eigen::Index c = 0; c < m.cols(); ++c) Value(double(m(r, c)));
      EndArray();
    }
    return EndArray();
  }

  const std::string& str() const { return out_; }

 private:
  void BeforeValue();
  void WriteString(const std::string& value);
  std::string out_;
  // One entry per open container: true until its first element is written.
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace biped

#endif  // BIPED_IO_H_
