// hair4d: multi-view hair capture in motion. `hair4d --help` lists the
// subcommands; every subcommand answers --help.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "apps/command.h"
#include "apps/commands.h"
#include "core/util/error.h"

int main(int argc, char** argv) {
  // Cost volumes (up to ~160 MB each) are allocated and freed every frame. By default
  // glibc maps such blocks afresh each time, and the kernel then zeroes every page
  // on first touch; from the heap, a freed volume's pages are reused instead.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  CLI::App app{"hair4d: multi-view hair capture in motion (depth, orientation, tracked meshes)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hair4d 0.1.0");
  hair4d::apps::CommandRun run;
  hair4d::apps::AddAllCommands(app, &run);
  try {
    try {
      app.parse(argc, argv);  // flags parse into option fields, which may throw hair4d::Error
    } catch (const CLI::ParseError& e) {
      return app.exit(e);
    }
    return run ? run() : 1;
  } catch (const hair4d::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    return 3;
  }
}
