// Foxglove's own WebSocket protocol client (@foxglove/ws-protocol, what the Foxglove app
// uses) against sage-view: it takes the serverInfo and the advertised channels, subscribes
// to TOPICS, decodes each message from the channel's ros2msg schema with Foxglove's ROS 2 CDR
// decoder, and prints one JSON object (per topic: messages, decoded, the first one summarised).
// Exit 1 when a topic got nothing in time or a message does not decode.
//   node foxglove_client_check.mjs ws://127.0.0.1:8765 /sage/odometry,/sage/mission/status [SECONDS]
import wsProtocol from "@foxglove/ws-protocol";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const [url, list, seconds = "30"] = process.argv.slice(2);
if (!url || !list) {
  console.error("usage: node foxglove_client_check.mjs URL TOPIC[,TOPIC...] [SECONDS]");
  process.exit(2);
}
const wanted = list.split(",");
const out = { server: null, channels: 0, topics: {}, errors: [] };
for (const t of wanted) out.topics[t] = { messages: 0, decoded: 0, first: null };
const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const bySub = new Map();
const summarize = (v) => {
  if (ArrayBuffer.isView(v) || Array.isArray(v)) return v.length > 8 ? { length: v.length } : Array.from(v, summarize);
  if (typeof v === "bigint") return Number(v);
  if (v && typeof v === "object") return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, summarize(x)]));
  return v;
};
client.on("serverInfo", (i) => { out.server = { name: i.name, capabilities: i.capabilities }; });
client.on("error", (e) => out.errors.push(String(e?.message ?? e)));
client.on("advertise", (channels) => {
  out.channels += channels.length;
  for (const c of channels) {
    if (!wanted.includes(c.topic)) continue;
    const reader = c.schemaEncoding === "ros2msg" ? new MessageReader(parse(c.schema, { ros2: true })) : null;
    bySub.set(client.subscribe(c.id), { topic: c.topic, reader, encoding: c.encoding });
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const s = bySub.get(subscriptionId);
  if (!s) return;
  const t = out.topics[s.topic];
  t.messages += 1;
  try {
    const msg = s.reader ? s.reader.readMessage(data)
                         : JSON.parse(new TextDecoder().decode(data));
    t.decoded += 1;
    if (!t.first) t.first = summarize(msg);
  } catch (e) {
    if (out.errors.length < 5) out.errors.push(`${s.topic}: ${e?.message ?? e}`);
  }
});
const deadline = Date.now() + Number(seconds) * 1000;
while (Date.now() < deadline && !wanted.every((t) => out.topics[t].decoded >= 3)) {
  await new Promise((r) => setTimeout(r, 200));
}
client.close();
console.log(JSON.stringify(out));
process.exit(wanted.every((t) => out.topics[t].decoded > 0) && out.errors.length === 0 ? 0 : 1);
