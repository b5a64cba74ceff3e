// The Live Link Face remote control (stream/remote_control.h): commands sent as OSC datagrams
// from a loopback socket arrive in order with their slate and take, the replies the app sends
// come back to the sender (or to the send target) and are decoded from their bytes, the socket
// listens on loopback only unless told otherwise, and malformed or unknown input is named.
#include "stream/remote_control.h"

#include <gtest/gtest.h>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "loopback_udp.h"
#include "osc_message.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

// The commands received so far, waiting for `count` of them (up to 5 s: the listener runs on its
// own thread; nothing here depends on how fast).
std::vector<RemoteCommand> WaitFor(RemoteControl* rc, size_t count) {
  std::vector<RemoteCommand> got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got.size() < count && std::chrono::steady_clock::now() < deadline) {
    for (RemoteCommand& c : rc->Take()) got.push_back(c);
    if (got.size() < count) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return got;
}

TEST(RemoteControl, ParsesPortOrAddressAndPort) {
  const RemoteControlOptions a = ParseRemoteControl("8000");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8000);
  const RemoteControlOptions b = ParseRemoteControl("0.0.0.0:9001");
  EXPECT_EQ(b.host, "0.0.0.0");
  EXPECT_EQ(b.port, 9001);
  EXPECT_THROW(ParseRemoteControl("eight"), InputError);
  EXPECT_THROW(ParseRemoteControl("70000"), InputError);
  EXPECT_THROW(ParseRemoteControl("stage-pc:8000"), InputError);
  EXPECT_THROW(ParseRemoteControl(""), InputError);
}

TEST(RemoteControl, TakeFoldersAreNamedBySlateAndTake) {
  EXPECT_EQ(TakeFolderName("Scene 1", 3), "Scene 1_003");
  EXPECT_EQ(TakeFolderName("a/b:c", 12), "a_b_c_012");
  EXPECT_EQ(TakeFolderName("", 7), "take_007");
  EXPECT_EQ(TakeFolderName("..", 1), "__001");
}

TEST(RemoteControl, ANewTakeNeverGoesOverAnother) {
  const std::filesystem::path root = TestTempDir() / "takes";
  std::filesystem::remove_all(root);
  EXPECT_EQ(NewTakeFolder(root, "Scene", 1), root / "Scene_001");
  std::filesystem::create_directories(root / "Scene_001");
  EXPECT_EQ(NewTakeFolder(root, "Scene", 1), root / "Scene_001_2");
  // One asked for and not yet on disk counts as taken too.
  EXPECT_EQ(NewTakeFolder(root, "Scene", 1, {root / "Scene_001_2"}), root / "Scene_001_3");
  EXPECT_EQ(NewTakeFolder(root, "", 4), root / "take_004");
}

TEST(RemoteControl, DecodesEachArgumentAsTextOrANumber) {
  const auto m = DecodeRemoteMessage(EncodeOsc("/RecordStart", "si", {"Scene"}, {12}));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->path, "/RecordStart");
  ASSERT_EQ(m->args.size(), 2u);
  EXPECT_EQ(m->args[0].text, "Scene");
  EXPECT_FALSE(m->args[0].number.has_value());
  EXPECT_EQ(m->args[1].number, 12);
  const auto f = DecodeRemoteMessage(EncodeOsc("/Take", "f", {}, {7}));  // a float take, as some surfaces send
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->args.at(0).number, 7);
  EXPECT_FALSE(DecodeRemoteMessage({}).has_value());
  EXPECT_FALSE(DecodeRemoteMessage({'#', 'b', 'u', 'n', 'd', 'l', 'e', 0}).has_value());
  std::vector<std::uint8_t> cut = EncodeOsc("/RecordStart", "si", {"Scene"}, {12});
  cut.resize(cut.size() - 3);  // a truncated datagram
  EXPECT_FALSE(DecodeRemoteMessage(cut).has_value());
}

TEST(RemoteControl, RecordStartAndStopArriveInOrderAndAreConfirmed) {
  RemoteControl rc(RemoteControlOptions{"127.0.0.1", 0});
  ASSERT_GT(rc.port(), 0);
  EXPECT_EQ(rc.Describe(), "127.0.0.1:" + std::to_string(rc.port()));
  LoopbackReceiver controller;

  // The app's keep-alive: a battery and a thermal state, to the sender.
  controller.SendTo(rc.port(), EncodeOsc("/BatteryQuery"));
  OscReply battery = DecodeOsc(controller.Receive());
  EXPECT_EQ(battery.path, "/Battery");
  ASSERT_EQ(battery.types, "f");
  EXPECT_EQ(battery.floats[0], 1.0f);
  controller.SendTo(rc.port(), EncodeOsc("/ThermalsQuery"));
  OscReply thermals = DecodeOsc(controller.Receive());
  EXPECT_EQ(thermals.path, "/Thermals");
  ASSERT_EQ(thermals.types, "i");
  EXPECT_EQ(thermals.ints[0], 0);

  // A slate and take set first, then /RecordStart without arguments; then one with both.
  controller.SendTo(rc.port(), EncodeOsc("/Slate", "s", {"Intro"}));
  controller.SendTo(rc.port(), EncodeOsc("/Take", "i", {}, {4}));
  controller.SendTo(rc.port(), EncodeOsc("/RecordStart"));
  controller.SendTo(rc.port(), EncodeOsc("/RecordStop"));
  controller.SendTo(rc.port(), EncodeOsc("/RecordStart", "si", {"Scene 2"}, {9}));
  const std::vector<RemoteCommand> got = WaitFor(&rc, 3);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].kind, RemoteCommand::Kind::kRecordStart);
  EXPECT_EQ(got[0].slate, "Intro");
  EXPECT_EQ(got[0].take, 4);
  EXPECT_EQ(got[1].kind, RemoteCommand::Kind::kRecordStop);
  EXPECT_EQ(got[2].kind, RemoteCommand::Kind::kRecordStart);
  EXPECT_EQ(got[2].slate, "Scene 2");
  EXPECT_EQ(got[2].take, 9);

  rc.ConfirmRecordStart();
  const OscReply started = DecodeOsc(controller.Receive());
  EXPECT_EQ(started.path, "/RecordStartConfirm");
  ASSERT_EQ(started.types, "s");
  EXPECT_EQ(started.strings[0].substr(0, 6), "00:00:");
  EXPECT_EQ(started.strings[0].size(), 12u);  // HH:MM:SS.mmm
  rc.ConfirmRecordStop("/takes/Scene 2_009");
  const OscReply stopped = DecodeOsc(controller.Receive());
  EXPECT_EQ(stopped.path, "/RecordStopConfirm");
  ASSERT_EQ(stopped.types, "sss");
  EXPECT_EQ(stopped.strings[1], "/takes/Scene 2_009");
  EXPECT_EQ(stopped.strings[2], "");
}

TEST(RemoteControl, RepliesGoToTheSendTargetOnceSet) {
  RemoteControl rc(RemoteControlOptions{"127.0.0.1", 0});
  LoopbackReceiver controller, target;
  controller.SendTo(rc.port(), EncodeOsc("/OSCSetSendTarget", "si", {"127.0.0.1"}, {target.port()}));
  EXPECT_EQ(DecodeOsc(target.Receive()).path, "/OSCSetSendTargetConfirm");
  controller.SendTo(rc.port(), EncodeOsc("/BatteryQuery"));
  EXPECT_EQ(DecodeOsc(target.Receive()).path, "/Battery");
  // A target without its port is named, and the old one kept.
  controller.SendTo(rc.port(), EncodeOsc("/OSCSetSendTarget", "s", {"127.0.0.1"}));
  controller.SendTo(rc.port(), EncodeOsc("/ThermalsQuery"));
  EXPECT_EQ(DecodeOsc(target.Receive()).path, "/Thermals");
  bool named = false;
  for (const std::string& n : rc.Notices()) named = named || n.find("/OSCSetSendTarget needs") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(RemoteControl, UnknownCommandsAndGarbageAreNamedOnceAndIgnored) {
  RemoteControl rc(RemoteControlOptions{"127.0.0.1", 0});
  LoopbackReceiver controller;
  controller.SendTo(rc.port(), EncodeOsc("/Transport", "ss", {"10.0.0.2:9000", "/x.csv"}));
  controller.SendTo(rc.port(), EncodeOsc("/Transport", "ss", {"10.0.0.2:9000", "/x.csv"}));
  controller.SendTo(rc.port(), EncodeOsc("/VideoDisplayOff"));
  controller.SendTo(rc.port(), {'n', 'o', 't', ' ', 'o', 's', 'c'});
  controller.SendTo(rc.port(), EncodeOsc("/RecordStop"));  // the marker that the others were read
  ASSERT_EQ(WaitFor(&rc, 1).size(), 1u);
  const std::vector<std::string> notices = rc.Notices();
  int transport = 0, video = 0, garbage = 0;
  for (const std::string& n : notices) {
    transport += n.find("/Transport") != std::string::npos;
    video += n.find("/VideoDisplayOff") != std::string::npos;
    garbage += n.find("not an OSC message") != std::string::npos;
  }
  EXPECT_EQ(transport, 1);
  EXPECT_EQ(video, 1);
  EXPECT_EQ(garbage, 1);
}

TEST(RemoteControl, APortInUseIsRefusedByName) {
  RemoteControl first(RemoteControlOptions{"127.0.0.1", 0});
  try {
    RemoteControl second(RemoteControlOptions{"127.0.0.1", first.port()});
    ADD_FAILURE() << "a second listener on the same port was allowed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("another port"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RemoteControl(RemoteControlOptions{"192.0.2.1", 0}), InputError);  // not this machine's
}

}  // namespace
}  // namespace facecap
