// Writes every JSON schema of the official @foxglove/schemas package, one file per message, into
// the folder named by the second argument. The first argument is the unpacked package.
const fs = require("fs");
const path = require("path");
const [pkg, out] = process.argv.slice(2);
const schemas = require(path.resolve(pkg, "dist/jsonschema/index.js"));
fs.mkdirSync(out, { recursive: true });
let n = 0;
for (const [name, schema] of Object.entries(schemas)) {
  fs.writeFileSync(path.join(out, `${name}.json`), JSON.stringify(schema));
  n += 1;
}
console.log(`${n} schemas from ${pkg} into ${out}`);
