// Splitting and parsing of text fields, shared by the csv/TUM readers of this module.
#pragma once
#include <string>
#include <vector>

#include "core/time.h"

namespace dkvins::io::text {

std::string Trim(const std::string& s);
// Comma-separated fields, each trimmed. Empty fields are kept (column positions matter);
// with drop_trailing_empty a single trailing comma does not add a field.
std::vector<std::string> SplitComma(const std::string& line, bool drop_trailing_empty = false);
std::vector<std::string> SplitWhitespace(const std::string& line);
// Whole-field integer (optional leading '+'); false on junk or overflow.
bool ParseInt64(const std::string& text, Timestamp* v);
// Whole-field number; with require_finite, NaN/Inf are rejected (else they parse, so a
// reader can report them as such).
bool ParseDouble(const std::string& text, double* v, bool require_finite = true);

}  // namespace dkvins::io::text
