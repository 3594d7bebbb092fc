#include "core/transport.h"

#include <charconv>

namespace trigait::core {

std::string Endpoint::ToString() const { return host + ":" + std::to_string(port); }

std::optional<Endpoint> Endpoint::Parse(std::string_view text, bool allow_any_port) {
  // The port follows the last colon.
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) return std::nullopt;
  const std::string_view port_text = text.substr(colon + 1);
  unsigned port = 0;
  const auto [end, error] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (error != std::errc() || end != port_text.data() + port_text.size() ||
      (port == 0 && !allow_any_port) || port > 65535) {
    return std::nullopt;
  }
  return Endpoint{std::string(text.substr(0, colon)), static_cast<std::uint16_t>(port)};
}

}  // namespace trigait::core
