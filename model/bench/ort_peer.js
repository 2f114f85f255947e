// The ONNX Runtime peer of dfgap-bench (docs/performance.md): onnxruntime-node on the ONNX exports
// (dfgap.onnx_export's manifest), CPU execution provider, intra-op threads N, inter-op 1,
// sequential execution, all graph optimisations. Every graph reads the same frame as the engine
// (torch_peer.py frame); the graphs take turns frame by frame. Medians in milliseconds to OUT.
//
//   node model/bench/ort_peer.js --onnx DIR --frame FRAME_DIR --threads N [--iterations 20]
//        [--warmup 2] --json OUT        (NODE_PATH: where npm installed onnxruntime-node)
'use strict';
const fs = require('fs');
const path = require('path');
const ort = require('onnxruntime-node');

// The ONNX graph of each span and the frame tensors its inputs read.
const SPANS = {
  backbone: 'seg_backbone_opencv',
  features: 'seg_features',
  seg_full: 'seg_full',
  pose_vit: 'pose_vit',
  pose_full: 'pose_full',
};
const INPUT_OF = {image: 'image', crop: 'crop', geometry: 'geometry', cls: 'cls'};

function args(argv) {
  const a = {iterations: 20, warmup: 2, threads: 1};
  for (let i = 0; i < argv.length; i += 2) {
    const k = argv[i].replace(/^--/, '');
    if (!(k in a) && !['onnx', 'frame', 'json'].includes(k)) throw new Error(`unknown option ${argv[i]}`);
    a[k] = ['onnx', 'frame', 'json'].includes(k) ? argv[i + 1] : Number(argv[i + 1]);
  }
  for (const k of ['onnx', 'frame', 'json']) if (!a[k]) throw new Error(`--${k} is required`);
  return a;
}

function frameTensors(dir) {
  const doc = JSON.parse(fs.readFileSync(path.join(dir, 'frame.json')));
  const out = {};
  for (const key of Object.keys(INPUT_OF)) {
    const e = doc[key];
    const b = fs.readFileSync(path.join(dir, e.file));
    const ab = b.buffer.slice(b.byteOffset, b.byteOffset + b.length);
    out[key] = new ort.Tensor(e.dtype, e.dtype === 'int64' ? new BigInt64Array(ab) : new Float32Array(ab), e.shape);
  }
  return {source: doc.source, tensors: out};
}

function median(v) {
  const s = [...v].sort((x, y) => x - y);
  const n = s.length;
  return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2;
}

(async () => {
  const a = args(process.argv.slice(2));
  const manifest = JSON.parse(fs.readFileSync(path.join(a.onnx, 'manifest.json')));
  const frame = frameTensors(a.frame);
  const options = {intraOpNumThreads: a.threads, interOpNumThreads: 1, executionMode: 'sequential',
                   graphOptimizationLevel: 'all', executionProviders: ['cpu']};
  const runs = [];
  for (const [span, graph] of Object.entries(SPANS)) {
    const entry = manifest.graphs.find((g) => g.graph === graph && g.exported);
    if (!entry) continue;
    const session = await ort.InferenceSession.create(path.join(a.onnx, entry.file), options);
    const feeds = {};
    for (const input of entry.inputs) feeds[input.name] = frame.tensors[INPUT_OF[input.name]];
    runs.push({span, graph, session, feeds, ms: []});
  }
  let detections = null;
  for (let i = 0; i < a.warmup + a.iterations; ++i) {
    for (const r of runs) {
      const t0 = process.hrtime.bigint();
      const out = await r.session.run(r.feeds);
      if (r.span === 'seg_full') detections = out.boxes.dims[0];
      const ms = Number(process.hrtime.bigint() - t0) / 1e6;
      if (i >= a.warmup) r.ms.push(ms);
    }
  }
  const version = require('onnxruntime-node/package.json').version;
  const spans = {};
  const samples = {};
  for (const r of runs) {
    spans[r.span] = median(r.ms);
    samples[r.span] = r.ms;
  }
  fs.writeFileSync(a.json, JSON.stringify({peer: 'onnxruntime', version, threads: a.threads, iterations: a.iterations,
                                           warmup: a.warmup, frame: frame.source, detections, spans, samples}, null, 1) + '\n');
})().catch((e) => {
  console.error(`ort_peer.js: error: ${e.message}`);
  process.exit(1);
});
