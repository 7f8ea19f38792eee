// Runs a wasm32-wasip1 program (a test harness, usually) under Node.js's built-in WASI.
//
// .ci/cross sets it as cargo's runner:
//   CARGO_TARGET_WASM32_WASIP1_RUNNER="node /path/to/.ci/wasi-runner.mjs"
// and cargo calls `node wasi-runner.mjs path/to/test.wasm [harness args…]`. Node >= 20.
//
// The guest gets the harness arguments unchanged and the host environment (so RUST_BACKTRACE,
// RUST_TEST_THREADS, RUST_TEST_NOCAPTURE, PROPTEST_* and QUATLANES_* reach it). The current
// directory (cargo runs tests from the package root) is preopened twice: as `/`, so relative
// paths and proptest's absolutised `/tests/…` paths land in the package, and under its own
// absolute host path, so paths built from `env!("CARGO_MANIFEST_DIR")` resolve too. Nothing
// outside the package is visible. (wasm32-wasip1's std has no temp_dir() and no
// process::id(): both panic, so tests that write temporary files cannot run here; .ci/cross
// skips them.) The exit code is the guest's: 0 on success, 101 when libtest reports a failure. A trap (a panic: wasm has panic=abort; an out-of-bounds access) is reported on
// stderr and exits with 134, like a native abort.
import { readFile } from 'node:fs/promises';
import { basename } from 'node:path';
import process from 'node:process';
import { setFlagsFromString } from 'node:v8';

// Node's WASI imports are V8 fast API calls, which crash Node 20–22 with SIGSEGV on large
// modules (here: at random, mostly at exit after every test passed; nodejs/node#46777,
// #53087). Turn them off before any wasm is compiled; a test binary makes few WASI calls.
setFlagsFromString('--no-turbo-fast-api-calls');

// Loading node:wasi prints an ExperimentalWarning to stderr; keep every other warning.
process.removeAllListeners('warning');
process.on('warning', (w) => {
  if (w.name !== 'ExperimentalWarning') process.stderr.write(`${w.stack ?? w}\n`);
});
const { WASI } = await import('node:wasi');

const [wasmPath, ...guestArgs] = process.argv.slice(2);
if (!wasmPath) {
  process.stderr.write('usage: node wasi-runner.mjs MODULE.wasm [ARGS...]\n');
  process.exit(2);
}

const wasi = new WASI({
  version: 'preview1',
  args: [basename(wasmPath), ...guestArgs],
  env: process.env,
  preopens: { '/': process.cwd(), [process.cwd()]: process.cwd() },
  returnOnExit: true,
});

let code;
try {
  const module = await WebAssembly.compile(await readFile(wasmPath));
  const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
  code = wasi.start(instance);
} catch (e) {
  // The panic message (if any) is already on stderr; the trap's wasm stack adds nothing.
  process.stderr.write(`wasi-runner: ${basename(wasmPath)}: ${e}\n`);
  code = 134;
}
process.exit(code);
