#pragma once
/// HTML text for pages that stand alone: escaped text, base64 data URIs (so
/// that images travel inside the page), tables and the page around them. The
/// pages need no server and no network: whatever they show is in the file.
#include <string>
#include <string_view>
#include <vector>

namespace lamina {

/// `text` with & < > " ' written as entities: safe as element content and as
/// a quoted attribute value.
std::string html_escape(std::string_view text);

/// The bytes in base64 (RFC 4648, with padding, no line breaks).
std::string base64_encode(std::string_view bytes);

/// "data:<mime>;base64,<bytes in base64>", for an img's src.
std::string data_uri(std::string_view mime, std::string_view bytes);

/// A table; `header` and `rows` are HTML already (escape text first), and
/// `attributes` go into the opening tag as they are (e.g. class="numbers").
std::string html_table(const std::vector<std::string>& header,
                       const std::vector<std::vector<std::string>>& rows,
                       std::string_view attributes = "");

/// A whole page: doctype, UTF-8, the viewport for small screens, the escaped
/// `title`, `style` and `script` inlined in the head (the script deferred to
/// the end of parsing by listening for DOMContentLoaded itself), and `body`
/// (HTML).
std::string html_page(std::string_view title, std::string_view style, std::string_view script,
                      std::string_view body);

}  // namespace lamina
