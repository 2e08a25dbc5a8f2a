#pragma once
// Base64 (RFC 4648, with padding), for embedding binary files in HTML and JS.
#include <string>
#include <string_view>

namespace seamesh {

std::string base64_encode(std::string_view bytes);

}  // namespace seamesh
