// Comma-separated numbers as the command line's specs write them
// (--attitude 0,-30,90, --turn z,40,12, --wmm 40.41,-1.11,915, --accel-offsets
// -3,-3,-5, --columns 2,3,4): one way to split and read them for every
// library that owns such a spec, so they accept and refuse alike. Each
// parser keeps its own messages and ranges; these only say "is it a number".
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace imulab {

// The fields between `delimiter`s, blanks (space, tab) around each trimmed.
// "" gives one empty field; "a," gives "a" and "".
std::vector<std::string_view> split_fields(std::string_view text, char delimiter = ',');

// A finite decimal number ("-1.5", "+2", "1e3", ".5"), the whole field; not
// "", "1.5x", "0x10", "nan", "inf" or a value beyond double's range.
std::optional<double> parse_finite_number(std::string_view field);

// A whole decimal integer ("-128", "+7"); not "1.0", "1e2" or a value beyond
// int64's range.
std::optional<int64_t> parse_integer(std::string_view field);

// Every field of `text` a finite number (parse_finite_number), or nullopt.
std::optional<std::vector<double>> parse_number_list(std::string_view text, char delimiter = ',');

}  // namespace imulab
