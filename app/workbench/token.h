// The workbench's access token: random, printed once in its URL, required on every request.
#pragma once

#include <string>

namespace gs::workbench {

// 32 characters [0-9a-f] (128 bits) from getrandom(2). Throws std::runtime_error if the kernel
// gives no random bytes.
std::string makeToken();

// Compares in a time that does not depend on where the strings first differ.
bool sameToken(const std::string& given, const std::string& token);

} // namespace gs::workbench
