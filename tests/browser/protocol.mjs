// A Foxglove WebSocket client (the protocol's own, @foxglove/ws-protocol) against the viewer:
// connects, reads the server's info and advertised channels, subscribes to every channel, and
// checks each message it receives against its channel's advertised JSON schema (and, for
// foxglove.* schemas, against @foxglove/schemas' own). Prints a summary as JSON:
//   node protocol.mjs ws://HOST:PORT scenes N
//     once every channel has had a message and /scene N of them (the tests); past 60 s, what
//     it has with `"timedOut"` set (a slow machine only takes longer)
//   node protocol.mjs ws://HOST:PORT seconds S
//     after S seconds subscribed (a client watching; benches/viewer.sh)
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import Ajv from "ajv";
import foxgloveSchemas from "@foxglove/schemas/jsonschema.js";

const [url, until, countText] = process.argv.slice(2);
const count = Number(countText);
if (!url || !["scenes", "seconds"].includes(until) || !(count > 0)) {
  console.error("usage: node protocol.mjs ws://HOST:PORT scenes N | seconds S");
  process.exit(2);
}
const PATIENCE_MS = 60000;
const { FoxgloveClient } = wsProtocol;
const ajv = new Ajv({ strict: false, allErrors: true });
const client = new FoxgloveClient({
  ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});
const decoder = new TextDecoder();
const result = { serverInfo: null, channels: [], errors: [] };
const bySubscription = new Map();

client.on("serverInfo", (info) => { result.serverInfo = info; });
client.on("error", (e) => result.errors.push(String(e)));
client.on("advertise", (channels) => {
  for (const channel of channels) {
    const entry = {
      topic: channel.topic, schemaName: channel.schemaName, encoding: channel.encoding,
      schemaEncoding: channel.schemaEncoding, received: 0, invalid: 0, invalidSdk: 0,
      firstError: null, sample: null,
    };
    const advertised = ajv.compile(JSON.parse(channel.schema));
    const sdkName = channel.schemaName.startsWith("foxglove.") ? channel.schemaName.slice(9) : null;
    const sdk = sdkName ? ajv.compile(foxgloveSchemas[sdkName]) : null;
    entry.checkedAgainstSdk = sdk !== null;
    result.channels.push(entry);
    const id = client.subscribe(channel.id);
    bySubscription.set(id, { entry, advertised, sdk });
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const s = bySubscription.get(subscriptionId);
  if (!s) {
    result.errors.push(`a message for unknown subscription ${subscriptionId}`);
    return;
  }
  s.entry.received += 1;
  let msg;
  try {
    msg = JSON.parse(decoder.decode(data));
  } catch (e) {
    s.entry.invalid += 1;
    s.entry.firstError ??= `not JSON: ${e}`;
    return;
  }
  if (!s.advertised(msg)) {
    s.entry.invalid += 1;
    s.entry.firstError ??= ajv.errorsText(s.advertised.errors);
  }
  if (s.sdk && !s.sdk(msg)) {
    s.entry.invalidSdk += 1;
    s.entry.firstError ??= ajv.errorsText(s.sdk.errors);
  }
  s.entry.sample ??= msg;
});
const report = () => {
  client.close();
  console.log(JSON.stringify(result));
  process.exit(0);
};
const enough = () => {
  const scene = result.channels.find((c) => c.topic === "/scene");
  return result.channels.length > 0 && result.channels.every((c) => c.received >= 1)
    && scene !== undefined && scene.received >= count;
};
if (until === "seconds") {
  setTimeout(report, count * 1000);
} else {
  const started = Date.now();
  setInterval(() => {
    if (enough()) {
      report();
    } else if (Date.now() - started > PATIENCE_MS) {
      result.timedOut = `a message on every channel and ${count} on /scene`;
      report();
    }
  }, 50);
}
