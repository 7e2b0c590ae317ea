// Offline checks of Kubernetes manifests; run by validate-manifests.sh.
//   node validate-manifests.mjs WORKDIR FILE.yaml...
// validate-manifests.sh copies it next to the node_modules it needs;
// WORKDIR (for the generated TypeScript) must be under that directory.
// Each file may hold several documents. Prints one line per check and
// exits 1 if any failed.
//  1. schema: kubernetes-models' validators, compiled from the Kubernetes
//     OpenAPI schema (types, required fields, enums, formats);
//  2. field names: TypeScript's excess-property check against
//     kubernetes-types (the schema check lets unknown fields through);
//  3. references between the objects (names, labels, ports, $(VAR)s).
import fs from "node:fs";
import path from "node:path";
import { execFileSync } from "node:child_process";
import { parseAllDocuments } from "yaml";

const [tmp, ...files] = process.argv.slice(2);
let failures = 0;
const ok = (msg) => console.log(`  ok    ${msg}`);
const fail = (msg) => { console.log(`  FAIL  ${msg}`); failures++; };

const objects = [];
for (const file of files) {
  for (const doc of parseAllDocuments(fs.readFileSync(file, "utf8"))) {
    if (doc.errors.length) { fail(`${file}: ${doc.errors[0].message}`); continue; }
    const obj = doc.toJSON();
    if (obj) objects.push({ file, obj, id: `${obj.kind}/${obj.metadata?.name}` });
  }
}

// The module path of an apiVersion in kubernetes-models ("apps/v1",
// "v1") and in kubernetes-types ("apps/v1", "core/v1").
const modelsPath = (apiVersion) => apiVersion;
const typesPath = (apiVersion) => {
  const [group, version] = apiVersion.includes("/") ? apiVersion.split("/") : ["core", apiVersion];
  return `${group.split(".")[0]}/${version}`;
};

console.log("schema (kubernetes-models):");
for (const { obj, id, file } of objects) {
  let Model;
  try {
    Model = (await import(`kubernetes-models/${modelsPath(obj.apiVersion)}/${obj.kind}`))[obj.kind];
  } catch {
    fail(`${file}: ${id}: no schema for ${obj.apiVersion} ${obj.kind}`);
    continue;
  }
  try {
    new Model(obj).validate();
    ok(`${id} (${obj.apiVersion})`);
  } catch (e) {
    fail(`${file}: ${id}: ${e.message}`);
  }
}

console.log("field names (kubernetes-types, tsc excess-property check):");
{
  const lines = [];
  objects.forEach(({ obj }, i) => {
    lines.push(`import type { ${obj.kind} as T${i} } from "kubernetes-types/${typesPath(obj.apiVersion)}";`);
    lines.push(`export const o${i}: T${i} = ${JSON.stringify(obj, null, 1)};`);
  });
  const ts = path.resolve(tmp, "manifests.ts");
  fs.writeFileSync(ts, lines.join("\n") + "\n");
  const tsc = path.join(path.dirname(new URL(import.meta.url).pathname), "node_modules", ".bin", "tsc");
  try {
    execFileSync(tsc, ["--noEmit", "--strict", "--moduleResolution", "node", "--module", "es2022",
                       "--target", "es2022", ts], { stdio: "pipe", cwd: tmp });
    objects.forEach(({ id }) => ok(id));
  } catch (e) {
    const out = (e.stdout?.toString() ?? "") + (e.stderr?.toString() ?? "") || e.message;
    fail(`tsc rejected the manifests:\n${out.trim().split("\n").map((l) => "        " + l).join("\n")}`);
  }
}

console.log("references:");
const find = (kind, name) => objects.find(({ obj }) => obj.kind === kind && obj.metadata?.name === name)?.obj;
const matches = (selector, labels) =>
  Object.entries(selector ?? {}).every(([k, v]) => labels?.[k] === v);
const check = (cond, msg) => (cond ? ok(msg) : fail(msg));
for (const { obj: sts } of objects.filter(({ obj }) => obj.kind === "StatefulSet")) {
  const n = `StatefulSet/${sts.metadata.name}`;
  const pod = sts.spec.template;
  check(matches(sts.spec.selector?.matchLabels, pod.metadata?.labels), `${n}: selector matches the pod labels`);
  const gov = find("Service", sts.spec.serviceName);
  check(gov && gov.spec.clusterIP === "None", `${n}: serviceName ${sts.spec.serviceName} is a headless Service here`);
  const claims = (sts.spec.volumeClaimTemplates ?? []).map((c) => c.metadata.name);
  const volumes = (pod.spec.volumes ?? []).map((v) => v.name);
  for (const c of pod.spec.containers) {
    const cn = `${n} container ${c.name}`;
    for (const m of c.volumeMounts ?? []) {
      check(claims.includes(m.name) || volumes.includes(m.name),
            `${cn}: mount ${m.mountPath} names a volume or claim template (${m.name})`);
    }
    const env = new Set((c.env ?? []).map((e) => e.name));
    for (const ref of c.envFrom ?? []) {
      const cm = ref.configMapRef && find("ConfigMap", ref.configMapRef.name);
      check(cm, `${cn}: envFrom ConfigMap ${ref.configMapRef?.name} exists`);
      Object.keys(cm?.data ?? {}).forEach((k) => env.add(k));
    }
    for (const arg of [...(c.command ?? []), ...(c.args ?? [])]) {
      for (const [, v] of arg.matchAll(/\$\(([A-Za-z_][A-Za-z0-9_]*)\)/g)) {
        check(env.has(v), `${cn}: $(${v}) in "${arg}" is defined`);
      }
    }
    const ports = Object.fromEntries((c.ports ?? []).map((p) => [p.name, p.containerPort]));
    const numbers = new Set(Object.values(ports));
    for (const kind of ["startupProbe", "readinessProbe", "livenessProbe"]) {
      const p = c[kind];
      if (!p) continue;
      check(p.grpc !== undefined, `${cn}: ${kind} is a native gRPC probe`);
      if (p.grpc) check(numbers.has(p.grpc.port), `${cn}: ${kind} port ${p.grpc.port} is a container port`);
    }
    check(c.readinessProbe && c.livenessProbe, `${cn}: has readiness and liveness probes`);
    check(c.resources?.requests && c.resources?.limits, `${cn}: has resource requests and limits`);
    for (const [r, req] of Object.entries(c.resources?.requests ?? {})) {
      check(c.resources?.limits?.[r] !== undefined, `${cn}: ${r} request ${req} has a limit`);
    }
    // The listen port in the ConfigMap must be the container port the probes use.
    for (const arg of c.args ?? []) {
      const m = arg.match(/^--listen=\$\((\w+)\)$/);
      if (!m) continue;
      const cm = (c.envFrom ?? []).map((r) => find("ConfigMap", r.configMapRef?.name)).find((x) => x?.data?.[m[1]]);
      const port = Number(cm?.data?.[m[1]]?.split(":").pop());
      check(numbers.has(port), `${cn}: --listen port ${port} (ConfigMap) is the container port`);
    }
    for (const svc of objects.filter(({ obj }) => obj.kind === "Service").map(({ obj }) => obj)) {
      if (!matches(svc.spec.selector, pod.metadata?.labels)) continue;
      for (const sp of svc.spec.ports ?? []) {
        const target = sp.targetPort ?? sp.port;
        const okPort = typeof target === "string" ? target in ports : numbers.has(target);
        check(okPort, `Service/${svc.metadata.name}: port ${sp.port} targets ${target}, a port of ${cn}`);
      }
    }
  }
  for (const v of pod.spec.volumes ?? []) {
    if (v.secret) check(find("Secret", v.secret.secretName), `${n}: volume ${v.name}: Secret ${v.secret.secretName} exists`);
    if (v.configMap) check(find("ConfigMap", v.configMap.name), `${n}: volume ${v.name}: ConfigMap ${v.configMap.name} exists`);
  }
}
for (const { obj: svc } of objects.filter(({ obj }) => obj.kind === "Service")) {
  const pods = objects.filter(({ obj }) => obj.spec?.template && matches(svc.spec.selector, obj.spec.template.metadata?.labels));
  check(pods.length > 0, `Service/${svc.metadata.name}: its selector matches a pod template`);
}

console.log(failures ? `${failures} check(s) failed` : "all checks passed");
process.exit(failures ? 1 : 0);
