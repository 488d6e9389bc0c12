/// @file output_file.hpp
/// @brief Writing an output path safely. A regular file is replaced
///        atomically (through a uniquely named temporary file in the target's
///        folder); a symbolic link is written through to its target (atomically
///        there); a character device or FIFO is written directly (streamed,
///        never renamed over); `-` is standard output; anything else (a
///        directory, a block device, a socket) is refused. The library's file
///        writers use it; programs use it for their own outputs.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "imucal/result.hpp"

namespace imucal {

/// What an output path leads to once symbolic links are followed.
enum class OutputKind {
  standard_output,  ///< `-`: the process's standard output
  regular_file,     ///< a regular file, existing or to be created: replaced atomically
  stream,           ///< a character device or FIFO: written directly, never replaced
};

/// An output being written. Data go to a temporary file next to the target
/// (regular files) or straight to the stream; commit() makes a regular file
/// appear whole under its name, and a destroyed or abandon()ed output leaves
/// an existing file untouched and no temporary file behind. Temporary files
/// are registered for remove_temporaries_on_signal(). Move-only.
class OutputFile {
 public:
  /// Opens `path` for writing (see the file comment for what each kind of
  /// path gets). Before creating its temporary file it removes stale temporary
  /// files of the same target left by processes that no longer run (a
  /// SIGKILLed earlier run); removed_stale() names them.
  /// @param path the output path as the user gave it.
  /// @return the open output, or an ErrorCode::io / ErrorCode::invalid_argument
  ///         error naming the path and the reason.
  static Result<OutputFile> open(const std::string& path);

  OutputFile(OutputFile&& other) noexcept;             ///< takes over `other`
  OutputFile& operator=(OutputFile&& other) noexcept;  ///< abandons this, takes over `other`
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();  ///< abandons an output that was not committed

  /// Writes bytes (all of them, retrying short writes and EINTR).
  /// @param data the bytes.
  /// @return success or an ErrorCode::io error naming the path.
  Status write(std::string_view data);

  /// Finishes the output: a regular file is flushed to the device and renamed
  /// over its target (keeping the mode of the file it replaces); a stream is
  /// closed. After a failure nothing of the new data is left under the name.
  /// @return success or an ErrorCode::io error naming the path.
  Status commit();

  /// Drops what was written: the temporary file is removed, a stream closed.
  void abandon() noexcept;

  /// The path as given to open().
  const std::string& path() const noexcept { return path_; }
  /// The file actually written after following symbolic links (== path() when
  /// it is not a link).
  const std::string& target() const noexcept { return target_; }
  /// The kind of output.
  OutputKind kind() const noexcept { return kind_; }
  /// Stale temporary files that open() removed.
  const std::vector<std::string>& removed_stale() const noexcept { return removed_stale_; }

 private:
  OutputFile() = default;
  void release() noexcept;

  std::string path_, target_, temp_;
  OutputKind kind_ = OutputKind::regular_file;
  int fd_ = -1;
  bool done_ = true;
  unsigned keep_mode_ = 0;  // mode of the replaced file, 0 when there was none
  int slot_ = -1;           // signal-cleanup registration of temp_
  std::vector<std::string> removed_stale_;
};

/// Replaces `path` with `contents` through OutputFile: atomically for a
/// regular file (directly through a symbolic link to its target), written
/// directly to a character device or FIFO, to standard output for `-`.
/// Concurrent calls on the same path from any number of threads or processes
/// never fail because of each other, and a reader sees the old or a new file
/// whole, never part of one.
/// @param path the file to create or replace.
/// @param contents the bytes to write.
/// @return success, ErrorCode::invalid_argument for an empty path, or an
///         ErrorCode::io error naming the path and the reason.
Status write_file_atomic(const std::string& path, std::string_view contents);

/// One input of a command, for check_output_is_not_input().
struct NamedPath {
  std::string path;    ///< the path (`-` for standard input)
  std::string option;  ///< how the user named it, e.g. "--input"
};

/// Refuses an output that is the same file as one of the inputs (compared by
/// device and inode after following links, not by name; `-` compares the
/// standard streams). Only regular files are compared (reading and writing
/// /dev/null at once is harmless).
/// @param output the output path.
/// @param output_option how the user named it, e.g. "--output".
/// @param inputs the inputs of the same command.
/// @return success, or ErrorCode::invalid_argument
///         "--output 'rec.csv' is the same file as --input 'rec.csv': ...".
Status check_output_is_not_input(const std::string& output, const std::string& output_option,
                                 const std::vector<NamedPath>& inputs);

/// Removes the stale temporary files of `path` (after following links): files
/// `<target>.tmp.<pid>[.<suffix>]` in the target's folder, regular, owned by
/// this user, whose process no longer runs (left by a SIGKILLed run).
/// OutputFile::open() does this itself; programs call it to report the names.
/// @param path an output path.
/// @return the removed files.
std::vector<std::string> remove_stale_temporaries(const std::string& path);

/// Installs handlers of SIGINT, SIGTERM and SIGHUP that remove the temporary
/// files of every OutputFile still open, then end the process by the same
/// signal (default action). For programs (the imucal tool); the library never
/// installs signal handlers by itself. Idempotent.
void remove_temporaries_on_signal();

}  // namespace imucal
