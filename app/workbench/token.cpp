#include "token.h"

#include <sys/random.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace gs::workbench {

std::string makeToken() {
    unsigned char bytes[16];
    std::size_t got = 0;
    while (got < sizeof bytes) {
        const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw std::runtime_error(std::string("workbench: no random bytes for the token: ") + std::strerror(errno));
        }
        got += static_cast<std::size_t>(n);
    }
    static const char hex[] = "0123456789abcdef";
    std::string t;
    for (unsigned char b : bytes) {
        t += hex[b >> 4];
        t += hex[b & 15];
    }
    return t;
}

bool sameToken(const std::string& given, const std::string& token) {
    unsigned diff = given.size() == token.size() ? 0u : 1u;
    for (std::size_t k = 0; k < token.size(); ++k)
        diff |= static_cast<unsigned char>(token[k]) ^ static_cast<unsigned char>(k < given.size() ? given[k] : 0);
    return diff == 0;
}

} // namespace gs::workbench
