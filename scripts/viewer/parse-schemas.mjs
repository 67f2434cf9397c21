// Runs Lichtblick's own parseJsonSchema (packages/mcap-support/src/parseJsonSchema.ts, bundled
// with the esbuild of its node_modules) on JSON Schema files, and prints per file "ok" with
// the datatypes' field count, or the error the viewer would show for the channel.
//
//   node scripts/viewer/parse-schemas.mjs LICHTBLICK_DIR crates/msg/schemas/*.json crates/daemon/schemas/*.json
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import path from "node:path";

const [lb, ...files] = process.argv.slice(2);
const out = path.join(mkdtempSync(path.join(tmpdir(), "lb-parse-")), "parse.cjs");
execFileSync(path.join(lb, "node_modules/.bin/esbuild"), [
  path.join(lb, "packages/mcap-support/src/parseJsonSchema.ts"),
  "--bundle", "--platform=node", "--format=cjs", `--outfile=${out}`, "--log-level=warning",
]);
const { parseJsonSchema } = createRequire(import.meta.url)(out);
let refused = 0;
for (const f of files) {
  const schema = JSON.parse(readFileSync(f, "utf8"));
  try {
    const { datatypes } = parseJsonSchema(schema, schema.title ?? f);
    const n = [...datatypes.values()].reduce((a, d) => a + d.definitions.length, 0);
    console.log(`ok       ${f}: ${datatypes.size} datatypes, ${n} fields`);
  } catch (e) {
    refused += 1;
    console.log(`REFUSED  ${f}: ${e.message}`);
  }
}
process.exit(refused ? 1 : 0);
