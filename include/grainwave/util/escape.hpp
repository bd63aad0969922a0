#pragma once
// Text from a case file, a path or the data never becomes code: these
// functions quote it for the languages grainwave writes (HTML for
// report.html, gnuplot scripts for the figures).  docs/security.md says
// where each is used.
#include <string>
#include <string_view>

namespace grainwave {

/// `s` as HTML text or attribute value: & < > " ' become entities.
std::string html_escape(std::string_view s);

/// `s` as one gnuplot string literal, quotes included.  Single-quoted
/// gnuplot strings have no escapes but '' for a quote, so nothing inside can
/// end the string; control characters (a newline would end the command) are
/// replaced by spaces.
std::string gnuplot_string(std::string_view s);

}  // namespace grainwave
