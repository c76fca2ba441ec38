// Persistence of the current world, dataset, map and settings in IndexedDB (one object store,
// string keys), so they survive a reload. Every call resolves (errors are reported, not thrown):
// a browser without IndexedDB (or a private window that refuses it) just does not persist.

const DB = 'sonarmap';
const STORE = 'state';
let dbPromise = null;

function open() {
  if (!dbPromise) {
    dbPromise = new Promise((resolve, reject) => {
      const req = indexedDB.open(DB, 1);
      req.onupgradeneeded = () => req.result.createObjectStore(STORE);
      req.onsuccess = () => resolve(req.result);
      req.onerror = () => reject(req.error);
    });
  }
  return dbPromise;
}

function tx(mode, fn) {
  return open().then((db) => new Promise((resolve, reject) => {
    const t = db.transaction(STORE, mode);
    const result = fn(t.objectStore(STORE));
    t.oncomplete = () => resolve(result.result);
    t.onerror = () => reject(t.error);
    t.onabort = () => reject(t.error);
  }));
}

export function get(key) {
  return tx('readonly', (s) => s.get(key)).catch((e) => { console.warn('IndexedDB get', key, e); return undefined; });
}

export function set(key, value) {
  return tx('readwrite', (s) => s.put(value, key)).catch((e) => console.warn('IndexedDB set', key, e));
}

export function del(key) {
  return tx('readwrite', (s) => s.delete(key)).catch((e) => console.warn('IndexedDB delete', key, e));
}

export function clear() {
  return tx('readwrite', (s) => s.clear()).catch((e) => console.warn('IndexedDB clear', e));
}
