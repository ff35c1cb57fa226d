// The runtime path's one error convention (issue 28): a function that can fail returns
// Result<T, Error>, or Status where there is no value; an Error is a code and a message. The codes
// are the control protocol's (docs/protocol.md): a command method's error reaches the client with
// the code its engine chose and its message, unchanged. Drivers keep their own richer errors
// (pantilt::PtuError) below the engine, which turns them into these.
#pragma once

#include <string>
#include <string_view>
#include <utility>

#include "common/result.h"

namespace saccade {

enum class ErrorCode {
  BadJson,             // the line is not JSON
  BadRequest,          // JSON, but not a valid request (missing or wrong fields)
  UnsupportedVersion,  // "v" other than the protocol's version
  UnknownCommand,
  LineTooLong,
  PermissionDenied,  // a command that changes something, from outside root and the group
  TooManyClients,
  Timeout,       // the controller did not answer in time
  Busy,          // a queue was full
  SlowReader,    // the last line to a client dropped for not reading its replies
  NoEngine,      // no search engine is built into this daemon
  InvalidState,  // e.g. resume while not paused
  NotFound,      // a file named in the request does not exist
  IoError,       // writing a file failed (a full disk, a read-only folder); off the wire, a device
                 // or file that could not be opened or read
  Internal,
  // Not a reply's code: a parameter out of its range (validate(); the configuration's loader
  // turns it into its FILE: KEY: why error before any client connects).
  InvalidArgument,
};

// The code's name on the wire ("invalid_state").
constexpr std::string_view toString(ErrorCode c) {
  switch (c) {
    case ErrorCode::BadJson:
      return "bad_json";
    case ErrorCode::BadRequest:
      return "bad_request";
    case ErrorCode::UnsupportedVersion:
      return "unsupported_version";
    case ErrorCode::UnknownCommand:
      return "unknown_command";
    case ErrorCode::LineTooLong:
      return "line_too_long";
    case ErrorCode::PermissionDenied:
      return "permission_denied";
    case ErrorCode::TooManyClients:
      return "too_many_clients";
    case ErrorCode::Timeout:
      return "timeout";
    case ErrorCode::Busy:
      return "busy";
    case ErrorCode::SlowReader:
      return "slow_reader";
    case ErrorCode::NoEngine:
      return "no_engine";
    case ErrorCode::InvalidState:
      return "invalid_state";
    case ErrorCode::NotFound:
      return "not_found";
    case ErrorCode::IoError:
      return "io_error";
    case ErrorCode::Internal:
      return "internal";
    case ErrorCode::InvalidArgument:
      return "invalid_argument";
  }
  return "internal";
}

struct Error {
  ErrorCode code = ErrorCode::Internal;
  std::string message;  // for the client, as it is shown
};

// The value of a Status that succeeded.
struct Ok {};
using Status = Result<Ok, Error>;

// A failure that converts into any Result<T, Error> (and Status): `return fail(ErrorCode::X, "...")`.
inline Failure<Error> fail(ErrorCode code, std::string message) {
  return Failure<Error>{Error{code, std::move(message)}};
}
inline Failure<Error> fail(Error e) { return Failure<Error>{std::move(e)}; }
// validate()'s failure: the message names the field ("verify.ratio: must be in [0.1, 1]").
inline Failure<Error> invalidArgument(std::string message) {
  return fail(ErrorCode::InvalidArgument, std::move(message));
}

}  // namespace saccade
