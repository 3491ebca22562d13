// Runs an ONNX model under ONNX Runtime's CPU library (the npm package onnxruntime-node, which
// scripts/install_deps.sh puts in build/onnxruntime), for the export's parity tests and
// latency benchmark, and as a worked example for docs/export.md.
//
//   node scripts/ort_run.mjs MODEL.onnx IN_DIR OUT_DIR [--threads N] [--repeat R]
//
// Reads one float32 .npy per model input from IN_DIR (NAME.npy), writes one .npy per output to
// OUT_DIR. With --repeat R it also times R runs after a warm-up and prints
// {"median_ms", "min_ms", "runs", "threads"} as JSON. CRAFT_ORT_DIR overrides the package folder.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const ortDir = process.env.CRAFT_ORT_DIR || path.join(here, '..', 'build', 'onnxruntime');

function fail(message, code = 1) {
  process.stderr.write(`ort_run: ${message}\n`);
  process.exit(code);
}

function readNpy(file) {
  const buf = fs.readFileSync(file);
  if (buf.length < 10 || buf.toString('latin1', 1, 6) !== 'NUMPY') {
    fail(`${file}: expected a .npy file, found no NUMPY magic`);
  }
  const major = buf[6];
  const headerLen = major === 1 ? buf.readUInt16LE(8) : buf.readUInt32LE(8);
  const start = (major === 1 ? 10 : 12) + headerLen;
  const header = buf.toString('latin1', major === 1 ? 10 : 12, start);
  const descr = /'descr':\s*'([^']+)'/.exec(header);
  if (!descr || descr[1] !== '<f4' || /'fortran_order':\s*True/.test(header)) {
    fail(`${file}: expected little-endian float32 in C order, found header ${header.trim()}`);
  }
  const shape = /'shape':\s*\(([^)]*)\)/.exec(header)[1].split(',').filter((s) => s.trim())
    .map((s) => Number(s));
  const count = shape.reduce((a, b) => a * b, 1);
  const data = new Float32Array(buf.buffer.slice(buf.byteOffset + start,
    buf.byteOffset + start + 4 * count));
  return { shape, data };
}

function writeNpy(file, dims, data) {
  let header = `{'descr': '<f4', 'fortran_order': False, 'shape': (${dims.join(', ')}${
    dims.length === 1 ? ',' : ''}), }`;
  const pad = 64 - ((10 + header.length + 1) % 64);
  header += ' '.repeat(pad % 64) + '\n';
  const head = Buffer.alloc(10);
  head.write('\x93NUMPY', 0, 'latin1');
  head[6] = 1;
  head[7] = 0;
  head.writeUInt16LE(header.length, 8);
  const body = Buffer.from(new Float32Array(data).buffer);
  const tmp = `${file}.tmp`;
  fs.writeFileSync(tmp, Buffer.concat([head, Buffer.from(header, 'latin1'), body]));
  fs.renameSync(tmp, file);
}

function parseArgs(argv) {
  const positional = [];
  const options = { threads: 1, repeat: 0 };
  for (let i = 0; i < argv.length; ++i) {
    if (argv[i] === '--threads' || argv[i] === '--repeat') {
      const value = Number(argv[++i]);
      if (!Number.isInteger(value) || value < (argv[i - 1] === '--threads' ? 1 : 0)) {
        fail(`${argv[i - 1]}: expected a whole number, found '${argv[i]}'`, 2);
      }
      options[argv[i - 1].slice(2)] = value;
    } else {
      positional.push(argv[i]);
    }
  }
  if (positional.length !== 3) fail('usage: ort_run.mjs MODEL.onnx IN_DIR OUT_DIR [--threads N] [--repeat R]', 2);
  return { model: positional[0], inDir: positional[1], outDir: positional[2], ...options };
}

const args = parseArgs(process.argv.slice(2));
// ONNX Runtime's built-in telemetry client writes a session file (.ses) into $TMPDIR: give it a
// folder of its own, removed at exit, so that no run leaves a file behind.
const scratch = fs.mkdtempSync(path.join(os.tmpdir(), 'craft-ort-'));
process.env.TMPDIR = scratch;
process.on('exit', () => fs.rmSync(scratch, { recursive: true, force: true }));
let ort;
try {
  ort = createRequire(path.join(ortDir, 'package.json'))('onnxruntime-node');
} catch (e) {
  fail(`onnxruntime-node not found under ${ortDir} (scripts/install_deps.sh installs it): ${e.message}`);
}
const session = await ort.InferenceSession.create(args.model, {
  intraOpNumThreads: args.threads, interOpNumThreads: 1, executionProviders: ['cpu'],
}).catch((e) => fail(`${args.model}: ${e.message}`));
const feeds = {};
for (const name of session.inputNames) {
  const file = path.join(args.inDir, `${name}.npy`);
  if (!fs.existsSync(file)) fail(`${file}: expected the model input '${name}', found no file`);
  const { shape, data } = readNpy(file);
  feeds[name] = new ort.Tensor('float32', data, shape);
}
const outputs = await session.run(feeds).catch((e) => fail(`${args.model}: ${e.message}`));
fs.mkdirSync(args.outDir, { recursive: true });
for (const name of session.outputNames) {
  writeNpy(path.join(args.outDir, `${name}.npy`), outputs[name].dims, outputs[name].data);
}
if (args.repeat > 0) {
  const times = [];
  for (let i = 0; i < args.repeat; ++i) {
    const t0 = process.hrtime.bigint();
    await session.run(feeds);
    times.push(Number(process.hrtime.bigint() - t0) / 1e6);
  }
  times.sort((a, b) => a - b);
  console.log(JSON.stringify({ median_ms: times[Math.floor(times.length / 2)], min_ms: times[0],
    runs: times.length, threads: args.threads }));
}
