#include "pipeline/merge.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/io/capture_reader.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"
#include "pipeline/output_folder.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Chunk {
  fs::path folder;
  json run;
  int first = 0;
  int end = 0;  // half-open
};

std::string Range(int first, int end) { return std::to_string(first) + ":" + std::to_string(end); }

// The frame of a per-frame file name: "hair_000012.vtp" and "000012_l1.exr" → 12.
std::optional<int> FrameOfName(const std::string& name) {
  const size_t digits = name.find_first_of("0123456789");
  if (digits == std::string::npos || name.size() < digits + 6) return std::nullopt;
  for (size_t i = digits; i < digits + 6; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return std::nullopt;
  }
  return std::stoi(name.substr(digits, 6));
}

Chunk ReadChunk(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw IoError(folder.string(), "no such chunk folder");
  Chunk chunk;
  chunk.folder = fs::absolute(folder).lexically_normal();
  const fs::path run_path = folder / "run.json";
  if (!fs::exists(run_path)) {
    throw IoError(run_path.string(),
                  "missing: not a chunk (`hair4d run --frames A:B --template T --out` writes one)");
  }
  try {
    chunk.run = json::parse(ReadFile(run_path));
  } catch (const json::parse_error&) {
    throw FormatError(run_path.string(), "malformed JSON");
  }
  const std::string command = chunk.run.value("command", std::string("?"));
  if (command != "run") {
    throw FormatError(run_path.string(),
                      "written by `hair4d " + command + "`; a chunk is a `hair4d run` folder");
  }
  std::vector<int> frames;
  for (auto it = chunk.run["frames"].begin(); it != chunk.run["frames"].end(); ++it) {
    frames.push_back(std::stoi(it.key()));
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) throw FormatError(run_path.string(), "records no frame");
  chunk.first = frames.front();
  chunk.end = frames.back() + 1;
  if (static_cast<int>(frames.size()) != chunk.end - chunk.first) {
    throw FormatError(run_path.string(), "frames " + Range(chunk.first, chunk.end) +
                                             " with some missing: the run did not finish; "
                                             "rerun the same command to finish it");
  }
  const fs::path pvd = folder / "sequence" / "hair.pvd";
  std::vector<int> tracked;
  if (fs::exists(pvd)) {
    for (const PvdEntry& e : ReadPvd(pvd)) {
      if (const std::optional<int> f = FrameOfName(fs::path(e.file).filename().string())) {
        tracked.push_back(*f);
      }
    }
  }
  if (tracked != frames) {
    throw FormatError(pvd.string(), "lists " + std::to_string(tracked.size()) +
                                        " tracked frames of the chunk's " +
                                        std::to_string(frames.size()) + " (frames " +
                                        Range(chunk.first, chunk.end) +
                                        "): the run stopped before the end of its sequence; "
                                        "rerun the same command to finish it");
  }
  return chunk;
}

json WithoutThreads(json options) {
  if (options.is_object()) options.erase("threads");
  return options;
}

// The first key whose value differs between two options objects.
std::string FirstDifference(const json& a, const json& b) {
  for (auto it = a.begin(); it != a.end(); ++it) {
    if (!b.contains(it.key()) || b[it.key()] != *it) return it.key();
  }
  for (auto it = b.begin(); it != b.end(); ++it) {
    if (!a.contains(it.key())) return it.key();
  }
  return "?";
}

void CheckChunksBelongTogether(const std::vector<Chunk>& chunks) {
  const json options = WithoutThreads(chunks[0].run["options"]);
  for (size_t i = 1; i < chunks.size(); ++i) {
    const json other = WithoutThreads(chunks[i].run["options"]);
    if (other != options) {
      throw MismatchError(chunks[0].folder.string() + " and " + chunks[i].folder.string(),
                          "chunks run with different options (first: '" +
                              FirstDifference(options, other) +
                              "'); run every chunk of a "
                              "take with the same options and --template");
    }
  }
  if (chunks.size() > 1 && !options.contains("template")) {
    throw MismatchError(chunks[0].folder.string(),
                        "tracked without --template: each chunk built its own template, so "
                        "vertex ids differ between chunks; write one with `hair4d template` "
                        "and run every chunk with --template FILE");
  }
}

void CheckCoverage(const std::vector<Chunk>& chunks, int capture_frames,
                   const MergeOptions& options, const fs::path& capture) {
  const int w = options.overlap_frames;
  const std::string expected =
      w == 0 ? ""
             : " (--overlap-frames " + std::to_string(w) + " expects " + std::to_string(w) + ")";
  for (size_t i = 0; i < chunks.size(); ++i) {
    if (i > 0 && chunks[i].end - chunks[i].first <= w) {
      throw MismatchError(chunks[i].folder.string(), "frames " +
                                                         Range(chunks[i].first, chunks[i].end) +
                                                         ": a chunk must be longer than its " +
                                                         std::to_string(w) + " overlap frames");
    }
  }
  for (size_t i = 1; i < chunks.size(); ++i) {
    const Chunk& a = chunks[i - 1];
    const Chunk& b = chunks[i];
    const std::string both = a.folder.string() + " and " + b.folder.string();
    const int shared = a.end - b.first;
    if (shared < 0) {
      throw MismatchError(
          both, "gap between chunks: frames " + Range(a.end, b.first) + " are in no chunk");
    }
    if (shared != w) {
      throw MismatchError(both, "chunks overlap by " + std::to_string(shared) +
                                    " frames: both hold frames " +
                                    Range(b.first, std::min(a.end, b.end)) + expected);
    }
  }
  if (options.allow_partial) return;
  const int first = chunks.front().first, end = chunks.back().end;
  if (first != 0 || end != capture_frames) {
    throw MismatchError(capture.string(),
                        "the chunks hold frames " + Range(first, end) + " of the capture's " +
                            Range(0, capture_frames) +
                            "; add the missing chunks, or merge a part with --allow-partial");
  }
}

// Hard-links (else copies) `from` to `to`, replacing what is there; true when linked.
bool LinkFile(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (fs::exists(to) && fs::equivalent(from, to, ec)) return true;
  fs::create_directories(to.parent_path());
  const fs::path tmp = TemporarySibling(to);
  bool linked = true;
  fs::create_hard_link(from, tmp, ec);
  if (ec) {
    linked = false;
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing, ec);
    if (ec) throw IoError(to.string(), "cannot copy " + from.string() + ": " + ec.message());
  }
  fs::rename(tmp, to, ec);
  if (ec) {
    fs::remove(tmp);
    throw IoError(to.string(), "cannot write: " + ec.message());
  }
  return linked;
}

// The per-frame files of a chunk: everything below its subfolders but the journals' and
// eval's folders, the .pvd collections, the tracker's resume state and temporary files.
std::vector<fs::path> FrameFiles(const fs::path& folder) {
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(folder); it != fs::end(it); ++it) {
    const fs::path rel = fs::relative(it->path(), folder);
    const std::string top = rel.begin()->string();
    if (it->is_directory()) {
      if (top == "eval" || top == "strands" || top == "report") it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || std::distance(rel.begin(), rel.end()) < 2) continue;
    const std::string name = rel.filename().string();
    if (rel.extension() == ".pvd" || name == "tracker_state.bin" ||
        name.find(".tmp-") != std::string::npos) {
      continue;
    }
    files.push_back(rel);
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The tracked mesh of `frame` of `chunk`, checked to have the first chunk's topology.
PolyData ReadTrackedFrame(const OutputFolder& chunk, int frame, const PolyData* first) {
  const fs::path path = chunk.SequenceFramePath(frame);
  PolyData mesh = ReadPolyData(path);
  if (first == nullptr) return mesh;
  const PointArray* a = first->FindArray("vertex_id");
  const PointArray* b = mesh.FindArray("vertex_id");
  if (mesh.points.size() != first->points.size() || mesh.triangles != first->triangles ||
      (a == nullptr) != (b == nullptr) || (a != nullptr && a->values != b->values)) {
    throw MismatchError(path.string(), "tracked mesh of another topology than the first chunk's (" +
                                           std::to_string(mesh.points.size()) + " vertices, not " +
                                           std::to_string(first->points.size()) +
                                           "): chunks must track the same template");
  }
  return mesh;
}

// The seam between chunk `a` and the later chunk `b`: the frames both hold blended from a's
// meshes into b's, then the velocity of those frames and of b's first own frame from the
// merged meshes, written over the links in `merged`.
void WriteSeam(const Chunk& a, const Chunk& b, const Rig& rig, const PolyData& first,
               const OutputFolder& merged) {
  const OutputFolder from(a.folder, rig), to(b.folder, rig);
  const int w = a.end - b.first;
  PolyData previous = ReadTrackedFrame(from, b.first - 1, &first);
  for (int f = b.first; f <= a.end && f < b.end; ++f) {
    PolyData now = ReadTrackedFrame(to, f, &first);
    if (f < a.end) {
      const double t = static_cast<double>(f - b.first + 1) / (w + 1);
      const PolyData earlier = ReadTrackedFrame(from, f, &first);
      for (size_t v = 0; v < now.points.size(); ++v) {
        now.points[v] = (1 - t) * earlier.points[v] + t * now.points[v];
      }
      for (PointArray& array : now.point_arrays) {
        const PointArray* other = earlier.FindArray(array.name);
        if (array.type != PointArray::Type::kFloat32 || other == nullptr ||
            array.name == "velocity") {
          continue;
        }
        for (size_t k = 0; k < array.values.size(); ++k) {
          array.values[k] = (1 - t) * other->values[k] + t * array.values[k];
        }
        if (array.name == "normal" && array.components == 3) {
          for (size_t k = 0; k + 2 < array.values.size(); k += 3) {
            Eigen::Vector3d n(array.values[k], array.values[k + 1], array.values[k + 2]);
            if (n.norm() > 0) n.normalize();
            for (int c = 0; c < 3; ++c) array.values[k + c] = n[c];
          }
        }
      }
    }
    for (PointArray& array : now.point_arrays) {
      if (array.name != "velocity" || array.components != 3) continue;
      for (size_t v = 0; v < now.points.size(); ++v) {
        const Eigen::Vector3d vel = (now.points[v] - previous.points[v]) * rig.frame_rate_hz;
        for (int c = 0; c < 3; ++c) array.values[3 * v + c] = vel[c];
      }
    }
    merged.WriteSequenceFrame(f, now);
    previous = std::move(now);
  }
}

}  // namespace

MergeReport MergeChunks(const std::vector<fs::path>& chunk_folders, const fs::path& out,
                        const MergeOptions& options, const RunCallbacks& callbacks) {
  if (chunk_folders.empty()) throw OptionsError("CHUNKS", "no chunk folder given");
  if (options.overlap_frames < 0) {
    throw OptionsError("--overlap-frames", std::to_string(options.overlap_frames) + " < 0");
  }
  Timer timer;
  std::vector<Chunk> chunks;
  for (const fs::path& folder : chunk_folders) {
    chunks.push_back(ReadChunk(folder));
    std::error_code ec;
    if (fs::equivalent(folder, out, ec)) {
      throw OptionsError("--out",
                         out.string() + " is one of the chunks; merge into another folder");
    }
  }
  std::sort(chunks.begin(), chunks.end(),
            [](const Chunk& a, const Chunk& b) { return a.first < b.first; });
  CheckChunksBelongTogether(chunks);
  const fs::path capture_dir = chunks[0].run["options"].value("capture", std::string());
  const CaptureReader capture = CaptureReader::Open(capture_dir);
  CheckCoverage(chunks, capture.frame_count(), options, capture_dir);
  const Rig& rig = capture.rig();

  const fs::path journal_path = out / "run.json";
  if (fs::exists(journal_path)) {
    json existing;
    try {
      existing = json::parse(ReadFile(journal_path));
    } catch (const json::parse_error&) {
      throw FormatError(journal_path.string(), "malformed JSON; remove it to merge afresh");
    }
    if (existing.value("command", std::string("?")) != "merge") {
      throw OptionsError(journal_path.string(), "belongs to `hair4d " +
                                                    existing.value("command", std::string("?")) +
                                                    "`; merge into another --out");
    }
  }
  EnsureWritableDirectory(out);
  RemoveTemporaryLeftovers(out);

  // Topology, before anything is written.
  std::vector<PolyData> starts;
  for (const Chunk& c : chunks) {
    const OutputFolder folder(c.folder, rig);
    starts.push_back(ReadTrackedFrame(folder, c.first, starts.empty() ? nullptr : &starts[0]));
  }

  MergeReport report;
  report.chunks = static_cast<int>(chunks.size());
  report.first_frame = chunks.front().first;
  report.end_frame = chunks.back().end;
  const OutputFolder merged(out, rig);
  json frames = json::object(), seconds = json::object(), warnings = json::array(), list;
  long peak = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    const Chunk& c = chunks[i];
    if (callbacks.info) {
      callbacks.info("merge: frames " + Range(c.first, c.end) + " from " + c.folder.string());
    }
    const int own_from = i == 0 ? c.first : chunks[i - 1].end;  // the earlier chunk's before
    for (const fs::path& rel : FrameFiles(c.folder)) {
      const std::optional<int> f = FrameOfName(rel.filename().string());
      if (f && *f < own_from) continue;
      if (LinkFile(c.folder / rel, out / rel)) {
        ++report.linked_files;
      } else {
        ++report.copied_files;
      }
    }
    if (i > 0) WriteSeam(chunks[i - 1], c, rig, starts[0], merged);
    for (auto it = c.run["frames"].begin(); it != c.run["frames"].end(); ++it) {
      if (std::stoi(it.key()) >= own_from) frames[it.key()] = *it;
    }
    for (auto it = c.run["seconds_total"].begin(); it != c.run["seconds_total"].end(); ++it) {
      seconds[it.key()] = seconds.value(it.key(), 0.0) + it->get<double>();
    }
    for (const json& w : c.run.value("warnings", json::array())) {
      warnings.push_back(c.folder.filename().string() + ": " + w.get<std::string>());
    }
    peak = std::max(peak, c.run.value("peak_memory_bytes", 0L));
    list.push_back({{"folder", c.folder.string()}, {"first_frame", c.first}, {"end_frame", c.end}});
    if (callbacks.progress) {
      callbacks.progress(static_cast<int>(i) + 1, static_cast<int>(chunks.size()), c.first);
    }
  }
  std::vector<int> all;
  for (int f = report.first_frame; f < report.end_frame; ++f) all.push_back(f);
  merged.WritePvd(all);
  if (const std::vector<int> points = merged.PointFramesOnDisk(); !points.empty()) {
    merged.WritePointsPvd(points);
  }
  const json root = {{"command", "merge"},
                     {"version", "hair4d 0.1.0"},
                     {"options", chunks[0].run["options"]},
                     {"chunks", list},
                     {"overlap_frames", options.overlap_frames},
                     {"frames", frames},
                     {"seconds_total", seconds},
                     {"peak_memory_bytes", peak},
                     {"merge_seconds", timer.ElapsedSeconds()},
                     {"warnings", warnings}};
  WriteFileAtomically(journal_path, root.dump(2) + "\n");
  report.pvd = merged.PvdPath();
  report.journal = journal_path;
  return report;
}

}  // namespace hair4d
