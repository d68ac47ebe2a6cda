#include "biped/io.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <utility>

#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include "glog/logging.h"

namespace biped {

std::string FormatDouble(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

std::string FormatShort(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

namespace {

std::string Folder(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// What is at `path` if it is not a regular file (or nothing).
const char* NotARegularFile(const struct stat& st) {
  if (S_ISDIR(st.st_mode)) return "is a directory";
  if (S_ISLNK(st.st_mode)) return "is a symbolic link";
  if (S_ISFIFO(st.st_mode)) return "is a FIFO";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "is a device";
  if (S_ISSOCK(st.st_mode)) return "is a socket";
  return S_ISREG(st.st_mode) ? nullptr : "is not a regular file";
}

// The output's identity: its folder's real path and its name, so that
// "a/x" and "./a/../a/x" are the same output.
std::string Identity(const std::string& path) {
  char resolved[PATH_MAX];
  const std::string folder = Folder(path);
  if (::realpath(folder.c_str(), resolved) == nullptr) return path;
  return std::string(resolved) + "/" + BaseName(path);
}

}  // namespace

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  std::string field;
  while (std::getline(stream, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

bool ParseFiniteNumber(const std::string& text, double* value) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return false;
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end != begin + text.size()) return false;  // trailing text, or a NUL inside
  // ERANGE is an overflow (+-HUGE_VAL) or an underflow; a subnormal or zero
  // result of an underflow is a number.
  if (!std::isfinite(v) || (errno == ERANGE && std::abs(v) >= 1.0)) return false;
  *value = v;
  return true;
}

bool ReadRegularFile(const std::string& path, size_t max_bytes, std::string* contents,
                     std::string* error) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  struct stat st;
  if (::fstat(fd, &st) != 0 || NotARegularFile(st) != nullptr) {
    *error = path + ": " + (NotARegularFile(st) ? NotARegularFile(st) : "cannot stat") +
             ", not a file to read";
    ::close(fd);
    return false;
  }
  if (static_cast<size_t>(st.st_size) > max_bytes) {
    *error = path + ": " + std::to_string(st.st_size) + " bytes, more than the " +
             std::to_string(max_bytes) + " this reader accepts";
    ::close(fd);
    return false;
  }
  contents->clear();
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      *error = path + ": cannot read: " + std::strerror(errno);
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    contents->append(buffer, static_cast<size_t>(n));
    if (contents->size() > max_bytes) {  // it grew while being read
      *error = path + ": more than the " + std::to_string(max_bytes) +
               " bytes this reader accepts";
      ::close(fd);
      return false;
    }
  }
  ::close(fd);
  return true;
}

void OutputFiles::Add(const std::string& name, const std::string& path) {
  if (!path.empty()) outputs_.push_back({name, path, "", false});
}

std::optional<OptionError> OutputFiles::Check() const {
  std::vector<std::string> identities;
  for (const Output& o : outputs_) {
    const std::string folder = Folder(o.path);
    struct stat st;
    if (::stat(folder.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
      return OptionError{o.name, "cannot write '" + o.path + "': folder '" + folder +
                                     "' does not exist"};
    }
    if (::access(folder.c_str(), W_OK) != 0) {
      return OptionError{o.name, "cannot write '" + o.path + "': folder '" + folder +
                                     "' is not writable"};
    }
    if (::lstat(o.path.c_str(), &st) == 0 && NotARegularFile(st) != nullptr) {
      return OptionError{o.name, "'" + o.path + "' " + NotARegularFile(st) +
                                     "; an output must be a file (or not exist yet)"};
    }
    if (BaseName(o.path).size() > NAME_MAX) {
      return OptionError{o.name, "'" + o.path + "': the name is longer than " +
                                     std::to_string(NAME_MAX) + " bytes"};
    }
    const std::string identity = Identity(o.path);
    for (size_t k = 0; k < identities.size(); ++k) {
      if (identities[k] == identity) {
        return OptionError{o.name, "'" + o.path + "' is also the output of --" +
                                       outputs_[k].name};
      }
    }
    identities.push_back(identity);
  }
  return std::nullopt;
}

void OutputFiles::Set(const std::string& name, std::string contents) {
  for (Output& o : outputs_) {
    if (o.name == name) {
      o.contents = std::move(contents);
      o.set = true;
      return;
    }
  }
  LOG(FATAL) << "no output named " << name;
}

bool OutputFiles::Commit(std::string* error) const {
  // The files get the permissions a plain create would give them.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  std::vector<std::string> temporaries;
  auto remove_all = [&] {
    for (const std::string& t : temporaries) std::remove(t.c_str());
  };
  for (const Output& o : outputs_) {
    if (!o.set) continue;
    // A short name in the output's folder: it fits every name limit, and the
    // rename below stays on one file system.
    std::string temporary = Folder(o.path) + "/.tmp.XXXXXX";
    const int fd = ::mkstemp(temporary.data());
    if (fd < 0) {
      *error = o.path + ": cannot create a temporary file in its folder: " + std::strerror(errno);
      remove_all();
      return false;
    }
    temporaries.push_back(temporary);
    size_t written = 0;
    while (written < o.contents.size()) {
      const ssize_t n = ::write(fd, o.contents.data() + written, o.contents.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      written += static_cast<size_t>(n);
    }
    const bool complete = written == o.contents.size() &&
                          ::fchmod(fd, 0666 & ~mask) == 0 && ::close(fd) == 0;
    if (!complete) {
      *error = o.path + ": cannot write: " + std::strerror(errno);
      remove_all();
      return false;
    }
  }
  size_t k = 0;
  for (const Output& o : outputs_) {
    if (!o.set) continue;
    if (std::rename(temporaries[k].c_str(), o.path.c_str()) != 0) {
      *error = o.path + ": cannot replace it: " + std::strerror(errno);
      temporaries.erase(temporaries.begin(), temporaries.begin() + k);
      remove_all();
      return false;
    }
    ++k;
  }
  return true;
}

bool WriteFileAtomically(const std::string& path, const std::string& contents,
                         std::string* error) {
  OutputFiles outputs;
  outputs.Add(path, path);
  if (const std::optional<OptionError> invalid = outputs.Check()) {
    *error = invalid->message;
    return false;
  }
  outputs.Set(path, contents);
  return outputs.Commit(error);
}

void JsonWriter::BeforeValue() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!first_.empty()) {
    if (!first_.back()) out_ += ',';
    first_.back() = false;
  }
}

JsonWriter& JsonWriter::BeginObject() {
  BeforeValue();
  out_ += '{';
  first_.push_back(true);
  return *this;
}

JsonWriter& JsonWriter::EndObject() {
  CHECK(!first_.empty() && !after_key_);
  first_.pop_back();
  out_ += '}';
  return *this;
}

JsonWriter& JsonWriter::BeginArray() {
  BeforeValue();
  out_ += '[';
  first_.push_back(true);
  return *this;
}

JsonWriter& JsonWriter::EndArray() {
  CHECK(!first_.empty() && !after_key_);
  first_.pop_back();
  out_ += ']';
  return *this;
}

JsonWriter& JsonWriter::Key(const std::string& key) {
  CHECK(!after_key_);
  BeforeValue();
  WriteString(key);
  out_ += ':';
  after_key_ = true;
  return *this;
}

JsonWriter& JsonWriter::Value(double value) {
  if (!std::isfinite(value)) return Null();
  BeforeValue();
  out_ += FormatDouble(value);
  return *this;
}

JsonWriter& JsonWriter::Value(int value) {
  BeforeValue();
  out_ += std::to_string(value);
  return *this;
}

JsonWriter& JsonWriter::Value(bool value) {
  BeforeValue();
  out_ += value ? "true" : "false";
  return *this;
}

JsonWriter& JsonWriter::Value(const char* value) {
  return Value(std::string(value));
}

JsonWriter& JsonWriter::Value(const std::string& value) {
  BeforeValue();
  WriteString(value);
  return *this;
}

void JsonWriter::WriteString(const std::string& value) {
  out_ += '"';
  for (const char ch : value) {
    switch (ch) {
      case '"': out_ += "\\\""; break;
      case '\\': out_ += "\\\\"; break;
      case '\n': out_ += "\\n"; break;
      case '\t': out_ += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", ch);
          out_ += buffer;
        } else {
          out_ += ch;
        }
    }
  }
  out_ += '"';
}

JsonWriter& JsonWriter::Null() {
  BeforeValue();
  out_ += "null";
  return *this;
}

JsonWriter& JsonWriter::Value(const std::vector<double>& values) {
  BeginArray();
  for (const double v : values) Value(v);
  return EndArray();
}

}  // namespace biped
