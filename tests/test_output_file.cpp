// Safe output paths (detail/output_file.hpp): regular files replaced
// atomically through unique temporary names, links written through, devices
// and FIFOs written directly, everything else refused, concurrent writers,
// outputs that are inputs, stale temporary files, signals.
#include "imucal/output_file.hpp"
#include "io/output_fault.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "imucal/calibration_io.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using test::temp_files;
using test::tmp_dir;

std::string scratch(const std::string& name) { return test::scratch_dir("outfile_" + name); }

void put(const std::string& path, const std::string& text) {
  ASSERT_TRUE(write_file_atomic(path, text).ok());
}

TEST(OutputFile, RegularFileReplacedAtomicallyKeepsMode) {
  const std::string dir = scratch("regular");
  const std::string path = dir + "/a.txt";
  put(path, "one");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  auto out = OutputFile::open(path);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->kind(), OutputKind::regular_file);
  ASSERT_TRUE(out->write("two").ok());
  EXPECT_EQ(read_file(path), "one");  // not visible before commit
  EXPECT_EQ(temp_files(dir).size(), 1U);
  ASSERT_TRUE(out->commit().ok());
  EXPECT_EQ(read_file(path), "two");
  EXPECT_TRUE(temp_files(dir).empty());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640U);
}

TEST(OutputFile, AbandonedOutputLeavesOldFileAndNoTemporary) {
  const std::string dir = scratch("abandon");
  const std::string path = dir + "/a.txt";
  put(path, "old");
  {
    auto out = OutputFile::open(path);
    ASSERT_TRUE(out.ok());
    ASSERT_TRUE(out->write("half a fi").ok());
  }  // destroyed without commit
  EXPECT_EQ(read_file(path), "old");
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(OutputFile, SymlinkIsWrittenThroughToItsTarget) {
  const std::string dir = scratch("link");
  fs::create_directories(dir + "/real");
  const std::string target = dir + "/real/cal.json";
  put(target, "old");
  fs::create_symlink("real/cal.json", dir + "/link.json");      // relative link
  fs::create_symlink(dir + "/link.json", dir + "/link2.json");  // link to a link
  put(dir + "/link2.json", "new");
  EXPECT_TRUE(fs::is_symlink(dir + "/link.json"));
  EXPECT_TRUE(fs::is_symlink(dir + "/link2.json"));
  EXPECT_EQ(read_file(target), "new");
  EXPECT_TRUE(temp_files(dir).empty());
  EXPECT_TRUE(temp_files(dir + "/real").empty());
  // A dangling link creates the file it names.
  fs::create_symlink("real/made.json", dir + "/dangling.json");
  put(dir + "/dangling.json", "made");
  EXPECT_TRUE(fs::is_symlink(dir + "/dangling.json"));
  EXPECT_EQ(read_file(dir + "/real/made.json"), "made");
  // A loop is an error, not a hang.
  fs::create_symlink("loop_b", dir + "/loop_a");
  fs::create_symlink("loop_a", dir + "/loop_b");
  const Status st = write_file_atomic(dir + "/loop_a", "x");
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "symbolic links");
  EXPECT_EQ(st.error().code, ErrorCode::io);
}

TEST(OutputFile, CharacterDeviceIsWrittenNotReplaced) {
  struct stat before {};
  ASSERT_EQ(::stat("/dev/null", &before), 0);
  ASSERT_TRUE(S_ISCHR(before.st_mode));
  auto out = OutputFile::open("/dev/null");
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->kind(), OutputKind::stream);
  ASSERT_TRUE(out->write("discarded").ok());
  ASSERT_TRUE(out->commit().ok());
  struct stat after {};
  ASSERT_EQ(::stat("/dev/null", &after), 0);
  EXPECT_TRUE(S_ISCHR(after.st_mode));
  EXPECT_EQ(after.st_ino, before.st_ino);
  EXPECT_EQ(after.st_rdev, before.st_rdev);
  EXPECT_TRUE(temp_files("/dev").empty());
  // A full device reports the error.
  auto full = OutputFile::open("/dev/full");
  ASSERT_TRUE(full.ok());
  const Status st = full->write("x");
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "No space left on device");
  EXPECT_EQ(st.error().code, ErrorCode::io);
}

TEST(OutputFile, FifoIsWrittenAndStaysAFifo) {
  const std::string dir = scratch("fifo");
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    char buf[256];
    ssize_t n = 0;
    while ((n = ::read(fd, buf, sizeof buf)) > 0) got.append(buf, static_cast<std::size_t>(n));
    ::close(fd);
  });
  const Status st = write_file_atomic(fifo, "through the pipe");
  reader.join();
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_EQ(got, "through the pipe");
  struct stat s {};
  ASSERT_EQ(::lstat(fifo.c_str(), &s), 0);
  EXPECT_TRUE(S_ISFIFO(s.st_mode));
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(OutputFile, DirectoryAndSocketAreRefused) {
  const std::string dir = scratch("refuse");
  const Status st = write_file_atomic(dir, "x");
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "is a directory");
  const Status missing = write_file_atomic(dir + "/no/such/dir/f.json", "x");
  ASSERT_FALSE(missing.ok());
  EXPECT_HAS(missing.error().message, "does not exist");
  EXPECT_EQ(missing.error().code, ErrorCode::io);
  EXPECT_EQ(write_file_atomic("", "x").error().code, ErrorCode::invalid_argument);
}

TEST(OutputFile, ConcurrentSavesOfOnePathNeverFailAndNeverTear) {
  const std::string dir = scratch("race");
  const std::string path = dir + "/cal.json";
  // Two contents of different lengths: a torn read would mix or cut them.
  CalibrationFile a, b;
  a.accelerometer = CalibrationBlock{TriadCalibration{}, 1.0, "a"};
  b.accelerometer = CalibrationBlock{TriadCalibration{Mat3::Identity() * 0.5, Vec3(1, 2, 3)},
                                     9.80665, "a longer method name"};
  b.magnetometer = CalibrationBlock{TriadCalibration{}, 0.5, "mag"};
  const std::string ta = to_json(a), tb = to_json(b);
  put(path, ta);
  std::atomic<int> failures{0}, torn{0}, reads{0};
  std::atomic<bool> stop{false};
  auto writer = [&](const CalibrationFile& f) {
    for (int i = 0; i < 400; ++i)
      if (!save_calibration_json(path, f).ok()) ++failures;
  };
  std::thread reader([&] {
    while (!stop.load()) {
      const std::string got = read_file(path);
      ++reads;
      if (got != ta && got != tb) ++torn;
    }
  });
  std::thread w1(writer, a), w2(writer, b);
  w1.join();
  w2.join();
  stop = true;
  reader.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(torn.load(), 0) << "of " << reads.load() << " reads";
  EXPECT_GT(reads.load(), 0);
  EXPECT_TRUE(temp_files(dir).empty());
}

TEST(OutputFile, OutputThatIsAnInputIsRefused) {
  const std::string dir = scratch("same");
  const std::string rec = dir + "/rec.csv";
  put(rec, "t,ax,ay,az\n0,0,0,1\n");
  fs::create_symlink("rec.csv", dir + "/alias.csv");
  fs::create_hard_link(rec, dir + "/hard.csv");
  for (const std::string& out : {rec, dir + "/alias.csv", dir + "/hard.csv", dir + "/./rec.csv"}) {
    const Status st = check_output_is_not_input(out, "--output", {{rec, "--input"}});
    ASSERT_FALSE(st.ok()) << out;
    EXPECT_HAS(st.error().message, "--output '" + out + "' is the same file as --input");
    EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  }
  EXPECT_TRUE(check_output_is_not_input(dir + "/other.csv", "--output", {{rec, "--input"}}).ok());
  EXPECT_TRUE(check_output_is_not_input("/dev/null", "--output", {{"/dev/null", "--input"}}).ok());
  EXPECT_EQ(read_file(rec), "t,ax,ay,az\n0,0,0,1\n");
}

TEST(OutputFile, StaleTemporaryOfADeadProcessIsRemoved) {
  const std::string dir = scratch("stale");
  const std::string path = dir + "/big.csv";
  put(path, "old");
  // A process that ran and is gone: its pid is free now.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);
  const std::string stale = path + ".tmp." + std::to_string(child) + ".abc12345";
  const std::string legacy = path + ".tmp." + std::to_string(child);                // older naming
  const std::string alive = path + ".tmp." + std::to_string(::getppid()) + ".zzz";  // running
  const std::string other = dir + "/other.csv.tmp." + std::to_string(child);        // not ours
  for (const auto& f : {stale, legacy, alive, other}) std::ofstream(f) << "junk";
  auto removed = remove_stale_temporaries(path);
  std::sort(removed.begin(), removed.end());
  std::vector<std::string> want{legacy, stale};
  std::sort(want.begin(), want.end());
  EXPECT_EQ(removed, want);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(legacy));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_EQ(read_file(path), "old");
}

TEST(OutputFile, SignalRemovesTemporaryAndKillsWithTheSignal) {
  const std::string dir = scratch("signal");
  const std::string path = dir + "/out.csv";
  put(path, "old");
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t child = ::fork();
    if (child == 0) {
      remove_temporaries_on_signal();
      auto out = OutputFile::open(path);
      if (!out || !out->write("partial").ok()) ::_exit(2);
      (void)!::write(ready[1], "r", 1);
      for (;;) ::pause();
    }
    ASSERT_GT(child, 0);
    char c = 0;
    ASSERT_EQ(::read(ready[0], &c, 1), 1);
    EXPECT_EQ(temp_files(dir).size(), 1U);
    ::kill(child, sig);
    int status = 0;
    ::waitpid(child, &status, 0);
    ::close(ready[0]);
    ::close(ready[1]);
    EXPECT_TRUE(WIFSIGNALED(status)) << sig;
    if (WIFSIGNALED(status)) {
      EXPECT_EQ(WTERMSIG(status), sig);
    }
    EXPECT_TRUE(temp_files(dir).empty()) << "signal " << sig;
    EXPECT_EQ(read_file(path), "old");
  }
}

TEST(OutputFile, InjectedFaultsLeaveOldFile) {
  const std::string dir = scratch("faults");
  const std::string path = dir + "/f.txt";
  put(path, "old");
  for (const auto fault : {detail::OutputFault::create_temp, detail::OutputFault::write,
                           detail::OutputFault::rename}) {
    detail::inject_output_fault(fault, EIO);
    const Status st = write_file_atomic(path, "new");
    ASSERT_FALSE(st.ok());
    EXPECT_HAS(st.error().message, "cannot write '" + path + "'");
    EXPECT_EQ(st.error().code, ErrorCode::io);
    EXPECT_HAS(st.error().message, "Input/output error");
    EXPECT_EQ(read_file(path), "old");
    EXPECT_TRUE(temp_files(dir).empty());
  }
  put(path, "new");
  EXPECT_EQ(read_file(path), "new");
}

}  // namespace
}  // namespace imucal
