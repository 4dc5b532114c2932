// Independent reader for xjac logs: opens each MCAP with @mcap/core (indexed reader, CRCs on),
// validates every JSON message against the schema embedded in the file and, for Foxglove
// schemas, against @foxglove/schemas' own JSON schema, with ajv. Prints one JSON summary line
// per file and exits 1 on any failure.
//   node validate.mjs FILE.mcap|FOLDER ...
import { readdirSync, statSync } from "node:fs";
import { open } from "node:fs/promises";
import { join } from "node:path";
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import Ajv from "ajv";
import foxgloveSchemas from "@foxglove/schemas/jsonschema.js";

const REQUIRED_TOPICS = ["/joint_states", "/xjac/state", "/xjac/events", "/log", "/tf", "/tf_static", "/scene"];

function files(args) {
  const out = [];
  for (const arg of args) {
    if (statSync(arg).isDirectory()) {
      for (const name of readdirSync(arg).sort()) if (name.endsWith(".mcap")) out.push(join(arg, name));
    } else out.push(arg);
  }
  return out;
}

function finiteEverywhere(value) {
  if (typeof value === "number") return Number.isFinite(value);
  if (Array.isArray(value)) return value.every(finiteEverywhere);
  if (value && typeof value === "object") return Object.values(value).every(finiteEverywhere);
  return true;
}

async function check(path, decompressHandlers) {
  const ajv = new Ajv({ strict: false, allErrors: false });
  const handle = await open(path, "r");
  const failures = [];
  const counts = {};
  try {
    const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
    const validators = new Map();
    for (const [id, channel] of reader.channelsById) {
      const schema = reader.schemasById.get(channel.schemaId);
      if (!schema || schema.encoding !== "jsonschema" || channel.messageEncoding !== "json") {
        failures.push(`${channel.topic}: not a JSON channel with a jsonschema schema`);
        continue;
      }
      const embedded = JSON.parse(new TextDecoder().decode(schema.data));
      if (JSON.stringify(embedded).includes("$ref")) failures.push(`${channel.topic}: schema uses $ref`);
      const checks = [["embedded", ajv.compile(embedded)]];
      if (schema.name.startsWith("foxglove.")) {
        const official = foxgloveSchemas[schema.name.slice("foxglove.".length)];
        if (!official) failures.push(`${channel.topic}: unknown Foxglove schema ${schema.name}`);
        else checks.push(["@foxglove/schemas", ajv.compile(official)]);
      }
      validators.set(id, { topic: channel.topic, checks });
    }
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const { topic, checks } = validators.get(message.channelId) ?? { topic: "?", checks: [] };
      counts[topic] = (counts[topic] ?? 0) + 1;
      const payload = JSON.parse(new TextDecoder().decode(message.data));
      if (!finiteEverywhere(payload)) failures.push(`${topic}: non-finite number`);
      for (const [name, validate] of checks) {
        if (!validate(payload) && failures.length < 20) {
          failures.push(`${topic} @${message.logTime}: ${name}: ${ajv.errorsText(validate.errors)}`);
        }
      }
    }
    // a run without events (no hit, no start solve, no switch) has neither /xjac/events nor /log lines
    const optional = (topic) => topic === "/xjac/events" || (topic === "/log" && !counts["/xjac/events"]);
    for (const topic of REQUIRED_TOPICS) if (!counts[topic] && !optional(topic)) {
      failures.push(`missing topic ${topic}`);
    }
    if (counts["/tf_static"] > 1) failures.push(`/tf_static has ${counts["/tf_static"]} messages, not one`);
    const attachments = [];
    for await (const attachment of reader.readAttachments()) attachments.push(attachment.name);
    for (const name of ["task.yaml", "task.resolved.json"]) {
      if (!attachments.includes(name)) failures.push(`missing attachment ${name}`);
    }
    if (!reader.header.library.startsWith("xjac ")) failures.push(`library is ${reader.header.library}`);
  } catch (error) {
    failures.push(`unreadable: ${error}`);
  } finally {
    await handle.close();
  }
  return { file: path, messages: counts, failures };
}

const decompressHandlers = await loadDecompressHandlers();
let failed = 0;
for (const path of files(process.argv.slice(2))) {
  const result = await check(path, decompressHandlers);
  if (result.failures.length) failed += 1;
  console.log(JSON.stringify(result));
}
process.exit(failed ? 1 : 0);
