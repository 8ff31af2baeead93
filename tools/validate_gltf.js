// Validates glTF files with the Khronos glTF validator (npm's gltf-validator), printing each
// file's counts of errors, warnings, infos and hints and its first messages; exits 1 when any
// file has an error or a warning, 77 when the validator is not installed.
//
//   NODE_PATH=$(npm root -g) node tools/validate_gltf.js FILE.glb [FILE.gltf ...]
//   (after npm install -g gltf-validator; it is never a dependency of the build or the tests)
const fs = require("fs");
let validator;
try {
  validator = require("gltf-validator");
} catch (e) {
  console.log("skipped: gltf-validator is not installed (npm install -g gltf-validator)");
  process.exit(77);
}

(async () => {
  let bad = 0;
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    const i = report.issues;
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints`);
    for (const m of i.messages.slice(0, 10)) console.log(`  ${m.code} ${m.message} ${m.pointer || ""}`);
    if (i.numErrors + i.numWarnings > 0) bad++;
  }
  console.log(bad ? `glTF validation: ${bad} file(s) with errors or warnings` : "glTF validation: OK");
  process.exit(bad ? 1 : 0);
})();
