"""
Open a run in a real Foxglove viewer with the shipped layout, and take a screenshot.

The viewer is Foxglove Studio 1.48.0, the last open-source (MPL-2.0) build of the Foxglove app,
from npm (@foxglove/studio-base's browser bundle), hosted by ``index.html`` and ``host.js`` in
this folder with ``docs/foxglove_layout.json`` as the user's one layout, in headless Chromium
driven by Playwright.  So the screenshot shows what the layout and the run give in a viewer,
not a drawing of them.  Two sources:

- a run file (default): played over HTTP (the viewer's "remote file" source, range requests)
  from a server on 127.0.0.1;
- ``--live``: ``robot_vib_ctrl ros ros --live`` on its own ROS domain (loopback discovery),
  watched while it runs.  Studio 1.48 offers only the older subprotocol
  ``foxglove.websocket.v1``, so it connects through the recorder's bridge
  (``--live-compat-port``), as Lichtblick <= 1.21 does.

Needs Node.js with npm (the viewer is installed once into ``--cache``), Chromium
(``apt install chromium``) and ``pip install playwright`` (not a requirement of the package)::

    python docs/viewer/screenshot.py                     # records 'ros' for 10 s, then shoots
    python docs/viewer/screenshot.py --live              # the live view of 'ros', at t ~ 15 s
    python docs/viewer/screenshot.py --run runs/my-run --at 0.6 --out shot.png

Exit status 0 with the screenshot written; 1 with one line saying what is missing or what the
viewer reported.
"""

import argparse
from functools import partial
import http.server
import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
LAYOUT = ROOT / 'docs' / 'foxglove_layout.json'
DEFAULT_OUT = ROOT / 'docs' / 'figures' / 'foxglove_layout.png'
DEFAULT_LIVE_OUT = ROOT / 'docs' / 'figures' / 'foxglove_live.png'
#: ROS domain of the --live run (loopback discovery only)
LIVE_DOMAIN = 187
PACKAGES = ['react@17.0.2', 'react-dom@17.0.2', '@foxglove/studio-base@1.48.0']
BUNDLE = Path('node_modules') / '@foxglove' / 'studio-base' / 'assets' / 'index.js'
TYPES = {'.html': 'text/html', '.js': 'text/javascript', '.json': 'application/json',
         '.wasm': 'application/wasm', '.mcap': 'application/octet-stream',
         '.css': 'text/css', '.png': 'image/png', '.svg': 'image/svg+xml',
         '.woff2': 'font/woff2', '.ttf': 'font/ttf'}


class Failure(RuntimeError):
    """What stops the screenshot, in one line."""


def install_viewer(cache: Path) -> Path:
    """Install the viewer's npm packages into ``cache`` once; return it."""
    if (cache / BUNDLE).is_file():
        return cache
    npm = shutil.which('npm')
    if npm is None:
        raise Failure('npm is not installed (the viewer comes from the npm registry)')
    cache.mkdir(parents=True, exist_ok=True)
    print(f'installing {" ".join(PACKAGES)} into {cache} (once) ...', flush=True)
    done = subprocess.run([npm, 'install', '--prefix', str(cache), '--no-audit', '--no-fund',
                           '--loglevel=error', *PACKAGES], capture_output=True, text=True)
    if done.returncode != 0 or not (cache / BUNDLE).is_file():
        raise Failure(f'npm install failed: {done.stderr.strip().splitlines()[-1:]}')
    return cache


def record(duration: float, workdir: Path) -> Path:
    """Record the 'ros' scenario offline for ``duration`` s; return the run directory."""
    out = workdir / 'run'
    cmd = [sys.executable, '-m', 'robot_vib_ctrl', 'run', 'ros', '--quiet', '--out', str(out),
           '--set', f'run.duration={duration:g}']
    print('recording:', ' '.join(cmd[2:]), flush=True)
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise Failure(f'the run failed: {done.stderr.strip().splitlines()[-1:]}')
    return out


def start_live(seconds: float, workdir: Path):
    """
    Start ``robot_vib_ctrl ros ros --live`` for ``seconds`` of simulation time.

    Returns the process and the bridge's URL, once the recorder has logged it.
    """
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(LIVE_DOMAIN))
    cmd = [sys.executable, '-m', 'robot_vib_ctrl', 'ros', 'ros', '--quiet', '--live',
           '--live-port', '0', '--live-compat-port', '0', '--duration', f'{seconds:g}',
           '--domain-id', str(LIVE_DOMAIN), '--logdir', str(workdir / 'ros')]
    print('live run:', ' '.join(cmd[2:]), flush=True)
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env=env, cwd=workdir, start_new_session=True)
    deadline = time.monotonic() + 120
    for line in proc.stderr:
        urls = re.findall(r'ws://127\.0\.0\.1:\d+', line)
        if line.startswith('live view:') and len(urls) == 2:
            threading.Thread(target=proc.stderr.read, daemon=True).start()   # keep it drained
            return proc, urls[1]
        if time.monotonic() > deadline:
            break
    stop(proc)
    raise Failure(f'the live run did not announce its live view (logs: {workdir / "ros"})')


def stop(proc) -> None:
    """End a process this script started (SIGINT, then SIGKILL)."""
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class Files(http.server.BaseHTTPRequestHandler):
    """GET/HEAD of a fixed set of roots, with single byte ranges (the remote-file source)."""

    def __init__(self, *args, routes, **kwargs):
        self.routes = routes
        super().__init__(*args, **kwargs)

    def log_message(self, *args):
        pass

    def _path(self):
        path = self.path.split('?', 1)[0]
        if path in self.routes:
            return self.routes[path]
        for prefix, base in self.routes.items():
            if prefix.endswith('/') and path.startswith(prefix):
                target = (base / path[len(prefix):]).resolve()
                if target.is_file() and base.resolve() in target.parents:
                    return target
        return None

    def do_HEAD(self):
        self.do_GET(body=False)

    def do_GET(self, body=True):
        path = self._path()
        if path is None or not path.is_file():
            self.send_error(404)
            return
        size = path.stat().st_size
        start, end, status = 0, size - 1, 200
        match = re.fullmatch(r'bytes=(\d*)-(\d*)', self.headers.get('Range', ''))
        if match and size:
            a, b = match.groups()
            start, end = (size - int(b), size - 1) if not a else (
                int(a), min(int(b), size - 1) if b else size - 1)
            if start > end or start >= size:
                self.send_error(416)
                return
            status = 206
        self.send_response(status)
        self.send_header('Content-Type', TYPES.get(path.suffix, 'application/octet-stream'))
        self.send_header('Accept-Ranges', 'bytes')
        self.send_header('Content-Length', str(end - start + 1))
        self.send_header('Access-Control-Allow-Origin', '*')
        if status == 206:
            self.send_header('Content-Range', f'bytes {start}-{end}/{size}')
        self.end_headers()
        if body:
            with open(path, 'rb') as f:
                f.seek(start)
                try:
                    self.wfile.write(f.read(end - start + 1))
                except (BrokenPipeError, ConnectionResetError):
                    pass                            # the viewer cancelled a read: fine


def serve(routes) -> http.server.ThreadingHTTPServer:
    """Serve ``routes`` (URL path -> file, or 'prefix/' -> folder) on 127.0.0.1, any free port."""
    server = http.server.ThreadingHTTPServer(('127.0.0.1', 0), partial(Files, routes=routes))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def shoot(url: str, out: Path, at, chromium: str, size=(1600, 900), timeout=120.0):
    """
    Open ``url``, let the viewer load the run, screenshot.

    A run file is sought to fraction ``at`` of it first; ``at`` None (live): the picture is
    taken ``timeout / 4`` s after the viewer connected.
    """
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise Failure('playwright is not installed (pip install playwright)') from None
    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=[
            '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist'])
        page = browser.new_page(viewport={'width': size[0], 'height': size[1]})
        page.on('pageerror', lambda exc: errors.append(str(exc)))
        page.goto(url, timeout=timeout * 1000)
        # a run file: the timeline's scrubber appears once its time range is known; live: the
        # data source panel names the connection
        ready = page.locator('[class*="Slider-root"]' if at is not None else
                             'text=/^ws:\\/\\/127/').first
        try:
            ready.wait_for(state='visible', timeout=timeout * 1000)
        except Exception:
            page.screenshot(path=str(out.with_suffix('.failed.png')))
            raise Failure(f'the viewer did not load the run within {timeout:g} s '
                          f'(page errors: {errors[:3]}; {out.with_suffix(".failed.png")})'
                          ) from None
        page.get_by_title('Data source').first.click()    # fold the sidebar: room for panels
        if at is None:
            page.wait_for_timeout(timeout / 4 * 1000)       # the live plots fill
        else:
            page.wait_for_timeout(10000)            # the run's messages load (the progress bar)
            box = ready.bounding_box()
            page.mouse.click(box['x'] + at * box['width'], box['y'] + box['height'] / 2)
            page.wait_for_timeout(8000)             # the 3D panel and the plots settle
        hint = page.get_by_label('Dismiss')         # the 3D panel's first-time hint
        if hint.count():
            hint.first.click()
        page.mouse.move(1, 1)                       # no hover tooltip in the picture
        page.wait_for_timeout(1000)
        out.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(out), timeout=timeout * 1000)
        missing = [t for t in panel_titles() if not page.get_by_text(t, exact=True).count()]
        browser.close()
    if missing:
        raise Failure(f'the viewer does not show the layout: no panel {missing} ({out})')
    return errors


def panel_titles(layout=LAYOUT):
    """Return the titles the layout gives its panels (what the viewer must show)."""
    configs = json.loads(layout.read_text())['configById'].values()
    return [c['title'] for c in configs if c.get('title')]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--run', type=Path, help='run directory or .mcap [records the ros scenario]')
    ap.add_argument('--duration', type=float, default=10.0, help='seconds to record [10]')
    ap.add_argument('--at', type=float, default=0.7,
                    help='where on the timeline to show, a fraction of the run [0.7]')
    ap.add_argument('--live', action='store_true',
                    help="watch a live run of 'ros' instead of playing a run file")
    ap.add_argument('--out', type=Path, default=None,
                    help=f'PNG [{DEFAULT_OUT.name}, --live: {DEFAULT_LIVE_OUT.name}, in '
                         'docs/figures]')
    ap.add_argument('--cache', type=Path,
                    default=Path.home() / '.cache' / 'robot_vib_ctrl' / 'foxglove-studio-1.48',
                    help='where the viewer is installed')
    ap.add_argument('--chromium', default=shutil.which('chromium') or '/usr/bin/chromium')
    args = ap.parse_args(argv)
    try:
        if not Path(args.chromium).is_file():
            raise Failure(f'no Chromium at {args.chromium} (apt install chromium, or --chromium)')
        cache = install_viewer(args.cache)
        out = args.out or (DEFAULT_LIVE_OUT if args.live else DEFAULT_OUT)
        if args.live:
            return watch_live(cache, out, args.chromium)
        with tempfile.TemporaryDirectory() as tmp:
            run = args.run if args.run is not None else record(args.duration, Path(tmp))
            mcaps = [run] if run.suffix == '.mcap' else sorted(run.glob('*.mcap'))
            if not mcaps:
                raise Failure(f'no .mcap in {run}')
            server = serve({'/': HERE / 'index.html', '/host.js': HERE / 'host.js',
                            '/layout.json': LAYOUT, '/run.mcap': mcaps[0],
                            '/node_modules/': cache / 'node_modules'})
            base = f'http://127.0.0.1:{server.server_address[1]}'
            url = f'{base}/?layoutId=robot_vib_ctrl&ds=remote-file&ds.url={base}/run.mcap'
            print(f'viewer: {url}', flush=True)
            try:
                errors = shoot(url, out, args.at, args.chromium)
            finally:
                server.shutdown()
    except Failure as exc:
        print(f'screenshot: {exc}', file=sys.stderr)
        return 1
    print(f'wrote {out}' + (f' (page errors: {errors[:3]})' if errors else ''))
    return 0


def watch_live(cache: Path, out: Path, chromium: str, seconds: float = 120.0) -> int:
    """Screenshot the live view of a run of 'ros' through the bridge; end the run."""
    with tempfile.TemporaryDirectory() as tmp:
        proc, bridge = start_live(seconds, Path(tmp))
        server = serve({'/': HERE / 'index.html', '/host.js': HERE / 'host.js',
                        '/layout.json': LAYOUT, '/node_modules/': cache / 'node_modules'})
        base = f'http://127.0.0.1:{server.server_address[1]}'
        url = f'{base}/?layoutId=robot_vib_ctrl&ds=foxglove-websocket&ds.url={bridge}'
        print(f'viewer: {url}', flush=True)
        try:
            errors = shoot(url, out, None, chromium)
        finally:
            server.shutdown()
            stop(proc)
    print(f'wrote {out}' + (f' (page errors: {errors[:3]})' if errors else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
