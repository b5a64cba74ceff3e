// Runs the Khronos glTF validator (npm package gltf-validator) on each GLB given and prints its
// issues; exits 1 when any file has an error (warnings are printed, not fatal), 2 when it
// cannot run at all.
// Usage: node validate.js VALIDATOR_MODULE_DIR FILE.glb...
'use strict';
const fs = require('fs');

let validator;
try {
  validator = require(require('path').resolve(process.argv[2]));
} catch (e) {
  console.error(`gltf-validator not found in ${process.argv[2]}: ${e.message}`);
  process.exit(2);
}
const files = process.argv.slice(3);
if (files.length === 0) {
  console.error('no GLB files given');
  process.exit(2);
}

(async () => {
  let errors = 0;
  for (const file of files) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      maxIssues: 0,
    });
    const issues = report.issues;
    console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
                `${issues.numInfos} infos, ${issues.numHints} hints (validator ${report.validatorVersion})`);
    for (const m of issues.messages.slice(0, 50)) {
      console.log(`  [${m.severity}] ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    errors += issues.numErrors;
  }
  process.exit(errors > 0 ? 1 : 0);
})().catch((e) => {
  console.error(`validator failed: ${e}`);
  process.exit(2);
});
