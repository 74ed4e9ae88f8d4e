// An independent reader of SAGE's MCAP recordings: Foxglove's own @mcap/core (indexed reader
// through the summary and chunk indexes, and the streaming reader over every record, both
// with CRC validation), zstd by fzstd, and every message decoded from its channel's ros2msg
// schema by Foxglove's ROS 2 CDR decoder (what the Foxglove app does). Prints one JSON
// object; exit 1 when a reader refuses the file or a message does not decode. Used by the
// record tests (components/record); installed by ./sage setup.
//   node mcap_check.mjs FILE.mcap [--no-decode]   (--no-decode: synthetic payloads, read only)
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";
import { open, readFile } from "node:fs/promises";

const path = process.argv[2];
const decode = !process.argv.includes("--no-decode");
if (!path) {
  console.error("usage: node mcap_check.mjs FILE.mcap [--no-decode]");
  process.exit(2);
}
const decompressHandlers = {
  zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))),
};

// A decoded message with long arrays replaced by their length (for a readable JSON line).
function summarize(v) {
  if (ArrayBuffer.isView(v) || Array.isArray(v)) {
    return v.length > 8 ? { length: v.length } : Array.from(v, summarize);
  }
  if (typeof v === "bigint") return Number(v);
  if (v && typeof v === "object") {
    return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, summarize(x)]));
  }
  return v;
}

async function indexed() {
  const fh = await open(path, "r");
  const { size } = await fh.stat();
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = new Uint8Array(Number(length));
      await fh.read(buf, 0, Number(length), Number(offset));
      return buf;
    },
  };
  try {
    const r = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    const topics = {}, first = {}, decoders = new Map();
    let messages = 0, bytes = 0, decoded = 0, trailing = 0;
    const decodeErrors = [];
    for await (const m of r.readMessages({ validateCrcs: true })) {
      const ch = r.channelsById.get(m.channelId);
      const t = ch.topic;
      topics[t] = (topics[t] ?? 0) + 1;
      messages += 1;
      bytes += m.data.byteLength;
      const schema = r.schemasById.get(ch.schemaId);
      if (!decode || !schema || schema.encoding !== "ros2msg") continue;
      try {
        if (!decoders.has(ch.id)) {
          const text = new TextDecoder().decode(schema.data);
          decoders.set(ch.id, new MessageReader(parse(text, { ros2: true })));
        }
        const reader = decoders.get(ch.id);
        const msg = reader.readMessage(m.data);
        decoded += 1;
        if (reader.lastReadHadTrailingBytes()) trailing += 1;
        if (!(t in first)) first[t] = summarize(msg);
      } catch (e) {
        if (decodeErrors.length < 5) decodeErrors.push(`${t}: ${e?.message ?? e}`);
      }
    }
    if (decodeErrors.length) throw new Error("decode: " + decodeErrors.join("; "));
    const schemas = [...r.schemasById.values()].map((s) => ({ name: s.name, encoding: s.encoding }));
    const channels = [...r.channelsById.values()].map((c) => ({
      topic: c.topic, encoding: c.messageEncoding, metadata: Object.fromEntries(c.metadata) }));
    return { profile: r.header.profile, library: r.header.library, messages, bytes, decoded,
             trailing, first, topics,
             chunks: r.chunkIndexes.length, statistics_messages: Number(r.statistics?.messageCount ?? -1),
             schemas, channels };
  } finally {
    await fh.close();
  }
}

async function stream() {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(await readFile(path));
  const topics = {}, channels = new Map();
  let messages = 0, footer = false;
  for (let rec; (rec = reader.nextRecord());) {
    if (rec.type === "Channel") channels.set(rec.id, rec.topic);
    if (rec.type === "Message") {
      const t = channels.get(rec.channelId);
      topics[t] = (topics[t] ?? 0) + 1;
      messages += 1;
    }
    if (rec.type === "Footer") footer = true;
  }
  return { messages, topics, footer, done: reader.done() };
}

const out = {};
let failed = false;
for (const [name, f] of [["indexed", indexed], ["stream", stream]]) {
  try {
    out[name] = await f();
  } catch (e) {
    out[name] = { error: String(e?.message ?? e) };
    failed = true;
  }
}
console.log(JSON.stringify(out));
process.exit(failed ? 1 : 0);
