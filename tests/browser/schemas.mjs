// The SDK's JSON schemas of the Foxglove messages the view sends, from @foxglove/schemas.
//   node schemas.mjs write   writes them to shared/view/schemas/ (npm run schemas)
//   node schemas.mjs check   fails unless the committed copies equal the package's
import { readFileSync, writeFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import path from "node:path";
import schemas from "@foxglove/schemas/jsonschema.js";

const USED = ["SceneUpdate"];
const dir = path.join(path.dirname(fileURLToPath(import.meta.url)), "../../shared/view/schemas");
const mode = process.argv[2];
let stale = 0;
for (const name of USED) {
  const file = path.join(dir, `foxglove.${name}.json`);
  const text = JSON.stringify(schemas[name], null, 2) + "\n";
  if (mode === "write") {
    writeFileSync(file, text);
  } else {
    let committed = "";
    try {
      committed = readFileSync(file, "utf8");
    } catch (e) {
      console.error(`missing: ${file}`);
    }
    if (committed !== text) {
      console.error(`${file} differs from @foxglove/schemas' ${name}: run npm run schemas`);
      stale += 1;
    }
  }
}
if (mode !== "write" && mode !== "check") {
  console.error("usage: node schemas.mjs write|check");
  process.exit(2);
}
process.exit(stale ? 1 : 0);
