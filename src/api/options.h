// Internal to the scripting API: typed access to an operation's option table, each error naming the
// operation and the option ("morph: option 'frames' must be an integer in [3, 10000]").
#pragma once
#include <initializer_list>
#include <string>
#include <string_view>

#include "levelmorph/api.h"

namespace lm::api {

const OptionValue* find(const Options& o, const char* name);  // nullptr when absent
double number(const Options& o, std::string_view op, const char* name, double def);
long integer(const Options& o, std::string_view op, const char* name, long def, long lo, long hi);
bool boolean(const Options& o, std::string_view op, const char* name, bool def);
std::string string(const Options& o, std::string_view op, const char* name, const std::string& def);
std::string choice(const Options& o, std::string_view op, const char* name, const std::string& def,
                   std::initializer_list<const char*> allowed);

}  // namespace lm::api
