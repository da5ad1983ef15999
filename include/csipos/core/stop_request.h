// SPDX-License-Identifier: MIT
// A stop asked for by a signal: SIGTERM, SIGINT or SIGHUP sets a flag that the live programs' loops poll,
// so they finish what is in flight (flush, wait for the broker's acknowledgements) and exit 0.
#pragma once

namespace csipos {

/// Installs the SIGTERM, SIGINT and SIGHUP handlers that set the flag (again: no effect).
void install_stop_request_handlers();
/// Whether a stop was asked for since the start (or the last clear_stop_request).
bool stop_requested();
/// Asks for a stop as a signal would (a test, or a program stopping itself).
void request_stop();
void clear_stop_request();

}  // namespace csipos
