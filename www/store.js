// Persistence of the current world, dataset, map and settings in IndexedDB, so they survive a
// reload. Every call resolves (a browser without IndexedDB, or a private window that refuses it,
// just does not persist); writes resolve to whether they were saved, and every failure also goes
// to the handler set with `onProblem`, so the page can say so (the data stays in its memory).
//
// Versions of the database (each upgrade runs the steps after the version found, in order):
//   1: one object store `state`, string keys: settings, world, worldKey, dataset (CSV), map (JSON).
//   2: adds `dataset-chunks` (auto-increment keys): CSV of sequences appended to the dataset since
//      `dataset` was written, so a robot run saves each new sequence, not the whole CSV again.

const DB = 'sonarmap';
export const VERSION = 2;
const STATE = 'state';
const CHUNKS = 'dataset-chunks';
let dbPromise = null;
let closed = null; // why the database was closed for good (another tab upgraded it)
// Problems met before the page sets its handler (the first reads start while the module loads)
// wait here and are handed over by `onProblem`.
const early = [];
let report = (problem) => early.push(problem);

/**
 * Set the handler of storage problems: `fn({kind, message})` with kind `failed` (a read or write
 * failed; `message` says what), `blocked` (another tab holds an older version open), `unblocked`
 * or `closed` (another tab upgraded or deleted the database: this page no longer saves).
 */
export function onProblem(fn) {
  report = fn;
  for (const problem of early.splice(0)) fn(problem);
}

function upgrade(db, oldVersion) {
  /* eslint-disable no-fallthrough */
  switch (oldVersion) {
    case 0:
      db.createObjectStore(STATE);
    case 1:
      db.createObjectStore(CHUNKS, { autoIncrement: true });
    default:
  }
}

function open() {
  if (closed) return Promise.reject(new Error(closed));
  if (!dbPromise) {
    dbPromise = new Promise((resolve, reject) => {
      const req = indexedDB.open(DB, VERSION);
      let blocked = false;
      req.onupgradeneeded = (e) => upgrade(req.result, e.oldVersion);
      req.onblocked = () => {
        blocked = true;
        report({ kind: 'blocked', message: 'Another sonarmap tab keeps the saved data open in an older format: close or reload that tab so this one can load and save its data.' });
      };
      req.onsuccess = () => {
        const db = req.result;
        db.onversionchange = (e) => {
          db.close();
          dbPromise = null;
          // newVersion is null when the database is being deleted (another tab, site settings).
          const what = e.newVersion === null ? 'deleted' : 'upgraded';
          closed = `the saved data was ${what} by another sonarmap tab`;
          report({ kind: 'closed', message: `The saved data was ${what} elsewhere (another sonarmap tab), so this tab no longer saves: reload it to go on saving (export what you need first).` });
        };
        if (blocked) report({ kind: 'unblocked', message: 'The saved data is open again.' });
        resolve(db);
      };
      req.onerror = () => {
        dbPromise = null;
        reject(req.error);
      };
    });
  }
  return dbPromise;
}

/** Runs `fn(stores)` in one transaction over `names`; resolves to the last request's result. */
function tx(names, mode, fn) {
  return open().then((db) => new Promise((resolve, reject) => {
    const t = db.transaction(names, mode);
    const stores = Object.fromEntries(names.map((n) => [n, t.objectStore(n)]));
    let request;
    try {
      request = fn(stores);
    } catch (e) {
      t.abort();
      reject(e);
      return;
    }
    t.oncomplete = () => resolve(request && request.result);
    t.onerror = () => reject(t.error);
    t.onabort = () => reject(t.error || new Error('the write was aborted'));
  }));
}

function failed(what, e) {
  const why = e && e.name ? `${e.name}: ${e.message}` : String(e);
  report({ kind: 'failed', message: `${what} failed (${why})` });
}

// A flag in localStorage (synchronous, unlike IndexedDB) that something was saved: on a first
// visit the page draws its default world without waiting for the database to answer.
const SAVED_FLAG = 'sonarmap.saved';

function markSaved() {
  try {
    localStorage.setItem(SAVED_FLAG, '1');
  } catch {
    // No localStorage (some private modes): `maybeSaved` then says true, and the page waits.
  }
}

/** Whether anything may have been saved (false only when surely nothing was). */
export function maybeSaved() {
  try {
    return localStorage.getItem(SAVED_FLAG) !== null;
  } catch {
    return true;
  }
}

/** The value saved under `key` (undefined when none or unreadable). */
export function get(key) {
  return tx([STATE], 'readonly', (s) => s[STATE].get(key)).catch((e) => {
    failed(`Reading the saved ${key}`, e);
    return undefined;
  });
}

/** Save `value` under `key`; resolves to whether it was saved. */
export function set(key, value) {
  return tx([STATE], 'readwrite', (s) => s[STATE].put(value, key)).then(() => {
    markSaved();
    return true;
  }, (e) => {
    failed(`Saving the ${key}`, e);
    return false;
  });
}

export function del(key) {
  return tx([STATE], 'readwrite', (s) => s[STATE].delete(key)).then(() => true, (e) => {
    failed(`Forgetting the saved ${key}`, e);
    return false;
  });
}

/** Forget everything saved. */
export function clear() {
  return tx([STATE, CHUNKS], 'readwrite', (s) => {
    s[CHUNKS].clear();
    return s[STATE].clear();
  }).then(() => {
    try {
      localStorage.removeItem(SAVED_FLAG);
    } catch {
      // nothing to remove
    }
    return true;
  }, (e) => {
    failed('Forgetting the saved data', e);
    return false;
  });
}

/** Save the whole dataset CSV (dropping the appended chunks) in one transaction. */
export function setDataset(csv) {
  return tx([STATE, CHUNKS], 'readwrite', (s) => {
    s[CHUNKS].clear();
    return s[STATE].put(csv, 'dataset');
  }).then(() => true, (e) => {
    failed('Saving the dataset', e);
    return false;
  });
}

/** Save the CSV of sequences appended to the saved dataset; resolves to whether it was saved. */
export function appendDataset(csv) {
  return tx([CHUNKS], 'readwrite', (s) => s[CHUNKS].put(csv)).then(() => true, (e) => {
    failed('Saving the new sequences', e);
    return false;
  });
}

/** The saved dataset: `{csv, chunks}` (the chunks' CSV in the order they were appended). */
export function getDataset() {
  return tx([STATE, CHUNKS], 'readonly', (s) => {
    const out = {};
    s[STATE].get('dataset').onsuccess = (e) => { out.csv = e.target.result; };
    const all = s[CHUNKS].getAll();
    all.onsuccess = () => { out.chunks = all.result; };
    return { get result() { return out; } };
  }).catch((e) => {
    failed('Reading the saved dataset', e);
    return { csv: undefined, chunks: [] };
  });
}

// Open the database as soon as this module runs: index.html loads it on its own, ahead of app.js
// and its imports, so the saved state is read while the rest of the page still loads. (A failure
// here is met again, and reported, by the first read.)
open().catch(() => {});
