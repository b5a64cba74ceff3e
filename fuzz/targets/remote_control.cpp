// The remote control's datagrams (stream/remote_control.h): any bytes a network peer sends are
// decoded into one OSC message or refused, and a decoded message's arguments are each text, a
// number or neither.
#include "stream/remote_control.h"
#include "fuzz_target.h"

FACECAP_FUZZ_TARGET(remote_control) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::vector<unsigned char> datagram(data.begin(), data.end());
  const std::optional<RemoteMessage> m = DecodeRemoteMessage(datagram);
  if (!m) return;
  if (m->path.empty() || m->path[0] != '/') Fail("a decoded message whose address does not start with '/'");
  for (const RemoteMessage::Arg& a : m->args) {
    if (a.text && a.number) Fail("an argument that is both text and a number");
  }
  TakeFolderName(m->args.empty() || !m->args[0].text ? std::string() : *m->args[0].text, 1);
}
