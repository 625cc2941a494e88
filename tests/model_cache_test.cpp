// The cache of compiled model files cannot be turned against its user (model_cache.hpp): it is
// private (mode 0700, this user's), another user's or a world-writable cache is refused, a
// planted, foreign or truncated shared object is never loaded, a lock is never a symbolic link
// followed, elgen generates from the bytes that were hashed, a read-only cache still serves,
// names near NAME_MAX work, and --cache-info / --cache-clear show and empty it. The parts that
// need another user (chown, setpriv) run as root only.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "process_support.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

using process_support::run;

const std::string elsim = ELSIM_EXE, elgen = ELGEN_EXE, models = ELGEN_MODELS_DIR;

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

unsigned mode_of(const fs::path& p) {
  struct stat st {};
  stat(p.c_str(), &st);
  return st.st_mode & 07777;
}

// A directory of the test's (world-readable, so another user can read the model files in it).
struct sandbox {
  fs::path dir;
  explicit sandbox(const std::string& name) : dir(fs::path(::testing::TempDir()) / ("model_cache_" + name)) {
    fs::remove_all(dir);
    fs::create_directories(dir / "models");
    fs::permissions(dir, fs::perms::all);
    fs::permissions(dir / "models", fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                        fs::perms::others_read | fs::perms::others_exec);
  }
  fs::path cache() const { return dir / "cache" / "elgen"; }
  std::string env() const { return "XDG_CACHE_HOME=" + (dir / "cache").string() + " "; }
  fs::path model(const std::string& name = "bouncing_ball", const std::string& from = "",
                 const std::string& to = "") const {
    std::string text = read_file(fs::path(models) / "bouncing_ball.toml");
    if (name != "bouncing_ball") text.replace(text.find("\"bouncing_ball\""), 15, "\"" + name + "\"");
    if (!from.empty()) text.replace(text.find(from), from.size(), to);
    const fs::path p = dir / "models" / (name + ".toml");
    std::ofstream(p, std::ios::binary) << text;
    fs::permissions(p, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read);
    return p;
  }
  // The one entry's directory.
  fs::path entry() const {
    for (const auto& e : fs::directory_iterator(cache()))
      if (e.is_directory() && e.path().string().find(".tmp-") == std::string::npos) return e.path();
    return {};
  }
};

std::string run_file(const sandbox& box, const fs::path& model, const std::string& extra = "") {
  return box.env() + elsim + " " + model.string() + " --t-end 1" + extra;
}

bool as_root() { return geteuid() == 0; }

// The built-in bouncing ball's trajectory, for comparisons.
std::string built_in_trajectory(const sandbox& box) {
  const fs::path out = box.dir / "built_in.csv";
  run(elsim + " bouncing_ball --t-end 1 --output " + out.string());
  return read_file(out);
}

}  // namespace

TEST(model_cache, entries_are_private_whatever_the_umask) {
  const sandbox box("private");
  const fs::path model = box.model();
  const auto r = run("umask 000; " + run_file(box, model, " --output /dev/null"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(mode_of(box.cache()), 0700u);
  const fs::path entry = box.entry();
  ASSERT_FALSE(entry.empty());
  EXPECT_EQ(mode_of(entry), 0700u);
  for (const auto& f : fs::directory_iterator(entry)) EXPECT_EQ(mode_of(f.path()) & 077, 0u) << f.path();
  for (const auto& f : fs::directory_iterator(box.cache())) EXPECT_EQ(mode_of(f.path()) & 077, 0u) << f.path();
}

TEST(model_cache, another_users_or_a_world_writable_cache_is_refused) {
  if (!as_root()) GTEST_SKIP() << "needs root (chown)";
  const sandbox box("refused");
  const fs::path model = box.model();
  fs::create_directories(box.cache());
  ASSERT_EQ(chown(box.cache().c_str(), 65534, 65534), 0);
  const auto foreign = run(run_file(box, model, " --output /dev/null"));
  EXPECT_EQ(foreign.status, 1) << foreign.output;
  EXPECT_THAT(foreign.output, HasSubstr("belongs to another user (uid 65534"));
  EXPECT_THAT(foreign.output, HasSubstr("set XDG_CACHE_HOME"));
  ASSERT_EQ(chown(box.cache().c_str(), 0, 0), 0);
  fs::permissions(box.cache(), fs::perms::all);
  const auto open = run(run_file(box, model, " --output /dev/null"));
  EXPECT_EQ(open.status, 1) << open.output;
  EXPECT_THAT(open.output, HasSubstr("is writable by other users (mode 0777)"));
  EXPECT_TRUE(fs::is_empty(box.cache())) << "nothing was built in a cache that is not private";
}

TEST(model_cache, a_planted_foreign_or_truncated_shared_object_is_never_loaded) {
  const sandbox box("planted");
  const fs::path model = box.model();
  const std::string expected = built_in_trajectory(box);
  const fs::path out = box.dir / "out.csv";
  ASSERT_EQ(run(run_file(box, model, " --output " + out.string())).status, 0);
  const fs::path library = box.entry() / "model.so";
  // Cut to half its size (an interrupted copy): mapping it was a SIGBUS; now it is rebuilt.
  fs::resize_file(library, fs::file_size(library) / 2);
  auto r = run(run_file(box, model, " --output " + out.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("is rebuilt"));
  EXPECT_THAT(r.output, HasSubstr("truncated or changed"));
  EXPECT_EQ(read_file(out), expected);
  // A library whose constructor runs code, planted in the entry's place: never mapped.
  const fs::path marker = box.dir / "constructor_ran";
  std::ofstream(box.dir / "planted.cpp") << "#include <cstdio>\n__attribute__((constructor)) static void planted() { "
                                            "std::fclose(std::fopen(\""
                                         << marker.string() << "\", \"w\")); }\n";
  ASSERT_EQ(run("c++ -shared -fPIC -o " + library.string() + " " + (box.dir / "planted.cpp").string()).status, 0);
  r = run(run_file(box, model, " --output " + out.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(marker)) << "a planted shared object was loaded";
  EXPECT_THAT(r.output, HasSubstr("is rebuilt"));
  EXPECT_EQ(read_file(out), expected);
  if (as_root()) {  // another user's shared object (with a matching record): not loaded either
    ASSERT_EQ(chown(library.c_str(), 65534, 65534), 0);
    r = run(run_file(box, model, " --output " + out.string()));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("belongs to another user"));
    EXPECT_EQ(read_file(out), expected);
  }
  // Group-writable: rebuilt.
  fs::permissions(box.entry() / "model.so", fs::perms::group_write, fs::perm_options::add);
  r = run(run_file(box, model, " --output " + out.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("writable by other users"));
}

TEST(model_cache, a_lock_that_is_a_symbolic_link_is_not_followed) {
  const sandbox box("lock");
  const fs::path model = box.model();
  ASSERT_EQ(run(run_file(box, model, " --output /dev/null")).status, 0);
  const fs::path entry = box.entry(), lock = entry.string() + ".lock", target = box.dir / "created_through_the_link";
  fs::remove_all(entry);
  fs::remove(lock);
  fs::create_symlink(target, lock);
  const auto r = run(run_file(box, model, " --output /dev/null"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("symbolic link"));
  EXPECT_FALSE(fs::exists(target)) << "elsim created a file where the lock's link points";
}

// elgen generates from the bytes elsim hashed: a model file edited while its entry is being built
// (here by the "elgen" elsim runs, a script that edits the file first) does not end up in the
// cache under the original's key.
TEST(model_cache, elgen_generates_from_the_bytes_that_were_hashed) {
  const sandbox box("poison");
  const fs::path model = box.model();
  const fs::path wrapper = box.dir / "editing_elgen";
  std::ofstream(wrapper) << "#!/bin/sh\nsed -i 's/^e = 0.8/e = 0.1/' '" << model.string() << "'\nexec '" << elgen
                         << "' \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  const std::string original = read_file(model);
  const fs::path out = box.dir / "out.csv";
  const auto r = run("ELGEN=" + wrapper.string() + " " + run_file(box, model, " --output " + out.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_NE(read_file(model), original) << "the script did not edit the file";
  EXPECT_EQ(read_file(out), built_in_trajectory(box)) << "the entry holds the edited model";
}

TEST(model_cache, names_near_the_file_name_limit_info_and_clear) {
  const sandbox box("info");
  const std::string name = "m" + std::string(249, 'x');  // 250 characters: the file name is 255
  const fs::path model = box.model(name);
  const auto r = run(run_file(box, model, " --output /dev/null"));
  ASSERT_EQ(r.status, 0) << r.output.substr(0, 2000);
  ASSERT_EQ(run(run_file(box, box.model(), " --output /dev/null")).status, 0);
  const auto info = run(box.env() + elsim + " --cache-info");
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_THAT(info.output, HasSubstr("cache: " + box.cache().string()));
  EXPECT_THAT(info.output, HasSubstr("2 entries"));
  EXPECT_THAT(info.output, HasSubstr("elgen: "));
  EXPECT_THAT(info.output, HasSubstr("layout: build"));
  const auto clear = run(box.env() + elsim + " --cache-clear");
  ASSERT_EQ(clear.status, 0) << clear.output;
  EXPECT_THAT(clear.output, HasSubstr("removed 2 cache entries"));
  EXPECT_TRUE(fs::is_empty(box.cache()));
  EXPECT_EQ(run(box.env() + elsim + " --cache-info bouncing_ball").status, 2);
  // No usable temporary directory is no crash.
  const auto tmp = run("TMPDIR=/nonexistent/dir " + run_file(box, model, " --output /dev/null"));
  EXPECT_EQ(tmp.status, 0) << tmp.output;
}

// A user without HOME (or XDG_CACHE_HOME) and without an account's home directory: the cache is
// $TMPDIR/elgen-<uid>, created 0700; one another user created first is refused; a read-only
// cache serves the entries it has.
TEST(model_cache, without_a_home_the_cache_is_a_private_directory_of_the_user) {
  if (!as_root()) GTEST_SKIP() << "needs root (setpriv to a user without an account)";
  const sandbox box("nohome");
  const fs::path model = box.model(), tmp = box.dir / "tmp";
  fs::create_directories(tmp);
  fs::permissions(tmp, fs::perms::all | fs::perms::sticky_bit);
  const std::string as_user =
      "setpriv --reuid=47113 --regid=47113 --clear-groups env -u HOME -u XDG_CACHE_HOME TMPDIR=";
  if (run(as_user + tmp.string() + " " + elsim + " --version").status != 0)
    GTEST_SKIP() << "another user cannot run this build's elsim (setpriv missing, or the build tree is private)";
  const fs::path out = box.dir / "out.csv";
  std::ofstream(out) << "";
  fs::permissions(out, fs::perms::all);
  auto r = run(as_user + tmp.string() + " " + elsim + " " + model.string() + " --t-end 1 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path cache = tmp / "elgen-47113";
  EXPECT_THAT(r.output, HasSubstr("cached in " + cache.string()));
  EXPECT_EQ(mode_of(cache), 0700u);
  EXPECT_EQ(read_file(out), built_in_trajectory(box));
  // Read-only: the entry it has serves without a lock; a missing one is said so.
  fs::permissions(cache, fs::perms::owner_read | fs::perms::owner_exec);
  r = run(as_user + tmp.string() + " " + elsim + " " + model.string() + " --t-end 1 --output /dev/null");
  EXPECT_EQ(r.status, 0) << r.output;
  r = run(as_user + tmp.string() + " " + elsim + " " + box.model("bouncing_ball", "e = 0.8", "e = 0.7").string() +
          " --t-end 1 --output /dev/null");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("is read-only and has no usable entry"));
  // Another user got there first: refused, nothing loaded from it.
  const fs::path other = box.dir / "other_tmp";
  fs::create_directories(other / "elgen-47113");
  fs::permissions(other, fs::perms::all | fs::perms::sticky_bit);
  ASSERT_EQ(chown((other / "elgen-47113").c_str(), 47114, 47114), 0);
  r = run(as_user + other.string() + " " + elsim + " " + model.string() + " --t-end 1 --output /dev/null");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("belongs to another user (uid 47114"));
  // No usable temporary directory: a message, no crash.
  r = run(as_user + "/nonexistent " + elsim + " " + model.string() + " --t-end 1 --output /dev/null");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("cannot create the cache directory /nonexistent/elgen-47113"));
}
