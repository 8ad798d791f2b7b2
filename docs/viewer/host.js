// Hosts Foxglove Studio 1.48's App (the exports of @foxglove/studio-base's browser bundle, on
// `self`) with two small services of its interfaces: settings kept in memory, and a layout
// storage that holds one layout, docs/foxglove_layout.json, as a user's imported layout.
'use strict';

class MemorySettings {
  constructor(values) {
    this.values = new Map(Object.entries(values));
    this.listeners = new Map();
  }
  get(key) { return this.values.get(key); }
  async set(key, value) {
    this.values.set(key, value);
    for (const cb of this.listeners.get(key) ?? []) cb(value);
  }
  addChangeListener(key, cb) {
    this.listeners.set(key, [...(this.listeners.get(key) ?? []), cb]);
  }
  removeChangeListener(key, cb) {
    this.listeners.set(key, (this.listeners.get(key) ?? []).filter((f) => f !== cb));
  }
}

class OneLayoutStorage {
  constructor(layout) {
    this.layout = layout;
    this.byNamespace = new Map();
  }
  of(namespace) {
    if (!this.byNamespace.has(namespace)) {
      this.byNamespace.set(namespace, new Map([[this.layout.id, this.layout]]));
    }
    return this.byNamespace.get(namespace);
  }
  async list(namespace) { return [...this.of(namespace).values()]; }
  async get(namespace, id) { return this.of(namespace).get(id); }
  async put(namespace, layout) { this.of(namespace).set(layout.id, layout); return layout; }
  async delete(namespace, id) { this.of(namespace).delete(id); }
  async importLayouts() {}
}

async function main() {
  const layoutData = await (await fetch('/layout.json')).json();
  const savedAt = new Date().toISOString();
  const layout = {
    id: 'robot_vib_ctrl', name: 'robot_vib_ctrl', permission: 'CREATOR_WRITE',
    baseline: { data: layoutData, savedAt }, working: undefined, syncInfo: undefined,
  };
  const S = self.AppSetting;
  const settings = new MemorySettings({
    [S.TELEMETRY_ENABLED]: false, [S.CRASH_REPORTING_ENABLED]: false,
    [S.COLOR_SCHEME]: 'light', [S.TIMEZONE]: 'UTC',
  });
  self.overwriteFetch();
  await self.waitForFonts();
  await self.initI18n();
  const app = React.createElement(self.App, {
    deepLinks: [window.location.href],
    appConfiguration: settings,
    dataSources: [new self.RemoteDataSourceFactory(), new self.McapLocalDataSourceFactory(),
                  new self.FoxgloveWebSocketDataSourceFactory()],
    layoutStorage: new OneLayoutStorage(layout),
    extensionLoaders: [],
    enableGlobalCss: true,
  });
  ReactDOM.render(app, document.getElementById('root'));
  console.debug('App rendered');
}

main().catch((err) => { console.error('host:', err); });
