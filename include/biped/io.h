// Small output helpers shared by the library and the tools: numbers that
// round-trip (17 significant digits, docs/conventions.md), a JSON writer, and
// atomic file writes (a reader never sees a half-written file).
#ifndef BIPED_IO_H_
#define BIPED_IO_H_

#include <string>
#include <vector>

#include "Eigen/Core"

namespace biped {

// %.17g: enough digits for any double to round-trip exactly.
std::string FormatDouble(double value);
// %.6g: a number in a message for people.
std::string FormatShort(double value);

// Writes `contents` to `path` through a temporary file in the same folder and
// a rename, so that `path` either keeps its old contents or gets all of the
// new ones.  Returns false and fills *error on failure.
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
