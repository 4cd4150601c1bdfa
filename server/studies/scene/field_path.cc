#include "server/studies/scene/field_path.h"

#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace laminate::studies {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

struct Segment {
  std::string name;
  int index = -1;  // -1: no [i]
};

absl::StatusOr<std::vector<Segment>> ParsePath(const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError("path: empty");
  std::vector<Segment> out;
  for (absl::string_view part : absl::StrSplit(path, '.')) {
    Segment s;
    const size_t open = part.find('[');
    if (open == absl::string_view::npos) {
      s.name = std::string(part);
    } else {
      if (part.back() != ']' || open == 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("path '", path, "': segment '", part, "' is not name or name[index]"));
      }
      s.name = std::string(part.substr(0, open));
      absl::string_view digits = part.substr(open + 1, part.size() - open - 2);
      if (!absl::SimpleAtoi(digits, &s.index) || s.index < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("path '", path, "': index '", digits, "' is not a non-negative integer"));
      }
    }
    if (s.name.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("path '", path, "': empty segment"));
    }
    out.push_back(std::move(s));
  }
  return out;
}

bool IsNumeric(const FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT:
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
      return true;
    default:
      return false;
  }
}

// Walks to the message holding the last field. `mutable_walk` creates unset
// singular sub-messages (setting a field of an unset message is fine).
struct Target {
  const Message* message = nullptr;
  Message* mutable_message = nullptr;
  const FieldDescriptor* field = nullptr;
  int index = -1;
};

absl::StatusOr<Target> Resolve(const Message* root, Message* mutable_root,
                               const std::string& path) {
  auto segments = ParsePath(path);
  if (!segments.ok()) return segments.status();
  const Message* m = root;
  Message* mm = mutable_root;
  std::string where;
  for (size_t k = 0; k < segments->size(); ++k) {
    const Segment& s = (*segments)[k];
    const FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(s.name);
    const std::string here = where.empty() ? s.name : absl::StrCat(where, ".", s.name);
    if (f == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("path '", path, "': ", m->GetDescriptor()->name(),
                                                     " has no field '", s.name, "'"));
    }
    const Reflection* r = m->GetReflection();
    if (f->is_map()) {
      return absl::InvalidArgumentError(absl::StrCat("path '", path, "': ", here, " is a map"));
    }
    if (f->is_repeated()) {
      if (s.index < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("path '", path, "': ", here, " is repeated: give an index, ", s.name, "[i]"));
      }
      const int size = r->FieldSize(*m, f);
      if (s.index >= size) {
        return absl::InvalidArgumentError(absl::StrCat("path '", path, "': ", here, "[", s.index,
                                                       "] out of range (", size, " elements)"));
      }
    } else if (s.index >= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("path '", path, "': ", here, " is not repeated: no index allowed"));
    }
    const bool last = k + 1 == segments->size();
    if (last) {
      if (!IsNumeric(f)) {
        return absl::InvalidArgumentError(absl::StrCat("path '", path, "': ", here, " is not numeric (",
                                                       f->cpp_type_name(), ")"));
      }
      return Target{m, mm, f, s.index};
    }
    if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) {
      return absl::InvalidArgumentError(
          absl::StrCat("path '", path, "': ", here, " is not a message, it has no fields"));
    }
    if (f->is_repeated()) {
      if (mm != nullptr) mm = mm->GetReflection()->MutableRepeatedMessage(mm, f, s.index);
      m = mm != nullptr ? mm : &r->GetRepeatedMessage(*m, f, s.index);
    } else {
      if (mm != nullptr) mm = mm->GetReflection()->MutableMessage(mm, f);
      m = mm != nullptr ? mm : &r->GetMessage(*m, f);
    }
    where = s.index >= 0 ? absl::StrCat(here, "[", s.index, "]") : here;
  }
  return absl::InternalError("unreachable");
}

template <typename T>
absl::StatusOr<T> Integral(const std::string& path, double value) {
  if (!(std::floor(value) == value) || value < static_cast<double>(std::numeric_limits<T>::lowest()) ||
      value > static_cast<double>(std::numeric_limits<T>::max())) {
    return absl::InvalidArgumentError(
        absl::StrCat("path '", path, "': ", value, " is not an integer in the field's range"));
  }
  return static_cast<T>(value);
}

}  // namespace

absl::StatusOr<double> GetNumericField(const Message& message, const std::string& path) {
  auto t = Resolve(&message, nullptr, path);
  if (!t.ok()) return t.status();
  const Message& m = *t->message;
  const Reflection* r = m.GetReflection();
  const FieldDescriptor* f = t->field;
  const int i = t->index;
  const bool rep = f->is_repeated();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE: return rep ? r->GetRepeatedDouble(m, f, i) : r->GetDouble(m, f);
    case FieldDescriptor::CPPTYPE_FLOAT: return rep ? r->GetRepeatedFloat(m, f, i) : r->GetFloat(m, f);
    case FieldDescriptor::CPPTYPE_INT32: return rep ? r->GetRepeatedInt32(m, f, i) : r->GetInt32(m, f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(m, f, i) : r->GetInt64(m, f));
    case FieldDescriptor::CPPTYPE_UINT32: return rep ? r->GetRepeatedUInt32(m, f, i) : r->GetUInt32(m, f);
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(m, f, i) : r->GetUInt64(m, f));
    default: return absl::InternalError("not numeric");
  }
}

absl::Status SetNumericField(Message* message, const std::string& path, double value) {
  if (!std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat("path '", path, "': value must be finite"));
  }
  auto t = Resolve(message, message, path);
  if (!t.ok()) return t.status();
  Message* m = t->mutable_message;
  const Reflection* r = m->GetReflection();
  const FieldDescriptor* f = t->field;
  const int i = t->index;
  const bool rep = f->is_repeated();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      rep ? r->SetRepeatedDouble(m, f, i, value) : r->SetDouble(m, f, value);
      return absl::OkStatus();
    case FieldDescriptor::CPPTYPE_FLOAT:
      rep ? r->SetRepeatedFloat(m, f, i, static_cast<float>(value)) : r->SetFloat(m, f, static_cast<float>(value));
      return absl::OkStatus();
    case FieldDescriptor::CPPTYPE_INT32: {
      auto v = Integral<int32_t>(path, value);
      if (!v.ok()) return v.status();
      rep ? r->SetRepeatedInt32(m, f, i, *v) : r->SetInt32(m, f, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_INT64: {
      auto v = Integral<int64_t>(path, value);
      if (!v.ok()) return v.status();
      rep ? r->SetRepeatedInt64(m, f, i, *v) : r->SetInt64(m, f, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_UINT32: {
      auto v = Integral<uint32_t>(path, value);
      if (!v.ok()) return v.status();
      rep ? r->SetRepeatedUInt32(m, f, i, *v) : r->SetUInt32(m, f, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_UINT64: {
      auto v = Integral<uint64_t>(path, value);
      if (!v.ok()) return v.status();
      rep ? r->SetRepeatedUInt64(m, f, i, *v) : r->SetUInt64(m, f, *v);
      return absl::OkStatus();
    }
    default:
      return absl::InternalError("not numeric");
  }
}

}  // namespace laminate::studies
