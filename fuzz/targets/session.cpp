// Recorded sessions: the input is tried as session.json (facecap.session metadata, with a
// round trip) and as frames.bin beside a valid session.json, which SessionReader opens,
// verifies and replays — the recovery paths for damaged, truncated and resynchronised records.
#include "capture/session_metadata.h"
#include "capture/session_reader.h"
#include "fuzz_target.h"

FACECAP_FUZZ_TARGET(session) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::filesystem::path folder = ScratchDir() / "session";
  std::filesystem::create_directories(folder);
  std::filesystem::remove(folder / SessionFiles::kFrames);
  std::filesystem::remove(folder / SessionFiles::kIndex);

  const auto metadata_path = WriteScratch("session/session.json", data);
  SessionMetadata metadata;
  if (ParsesOrRejects(metadata_path.string(), [&] { metadata = ReadSessionMetadata(folder); })) {
    WriteSessionMetadata(folder, metadata);
    if (!ParsesOrRejects(metadata_path.string(), [&] { ReadSessionMetadata(folder); })) {
      Fail("session metadata that parsed does not parse after WriteSessionMetadata");
    }
  }

  metadata = SessionMetadata();
  metadata.width = 8;
  metadata.height = 4;
  metadata.complete = true;
  WriteSessionMetadata(folder, metadata);
  WriteScratch("session/frames.bin", data);
  ParsesOrRejects(folder.string(), [&] {
    SessionReader reader(folder);
    (void)reader.Verify();
    for (std::size_t i = 0; i < reader.size(); ++i) (void)reader.Read(i);
  });
}
