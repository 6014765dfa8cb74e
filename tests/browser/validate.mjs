// Validates the JSON messages of a Foxglove export against JSON schemas: each foxglove.*
// message against @foxglove/schemas' own, every message against the schema its channel
// carries. Input: a JSON file of [{topic, schemaName, schema, messages: [...]}] (the Rust test
// reads the MCAP and writes it). Prints a summary as JSON.
//   node validate.mjs FILE
import { readFileSync } from "node:fs";
import Ajv from "ajv";
import foxgloveSchemas from "@foxglove/schemas/jsonschema.js";

const file = process.argv[2];
if (!file) {
  console.error("usage: node validate.mjs FILE");
  process.exit(2);
}
const ajv = new Ajv({ strict: false, allErrors: true });
const channels = JSON.parse(readFileSync(file, "utf8"));
const out = channels.map(({ topic, schemaName, schema, messages }) => {
  const own = ajv.compile(JSON.parse(schema));
  const sdkName = schemaName.startsWith("foxglove.") ? schemaName.slice(9) : null;
  const sdk = sdkName && foxgloveSchemas[sdkName] ? ajv.compile(foxgloveSchemas[sdkName]) : null;
  let invalid = 0, invalidSdk = 0, firstError = null;
  for (const m of messages) {
    if (!own(m)) { invalid += 1; firstError ??= ajv.errorsText(own.errors); }
    if (sdk && !sdk(m)) { invalidSdk += 1; firstError ??= ajv.errorsText(sdk.errors); }
  }
  return { topic, schemaName, checked: messages.length, checkedAgainstSdk: sdk !== null,
           sdkHasSchema: sdkName === null || Boolean(foxgloveSchemas[sdkName]),
           invalid, invalidSdk, firstError };
});
console.log(JSON.stringify(out));
