# SPDX-License-Identifier: Apache-2.0
"""A real reliad for the Python reader's tests and bench: the bundled recording replayed as the head and
hands, published at 90 Hz under a name of the caller's, in a runtime folder of its own."""
import os
import shutil
import signal
import subprocess
import tempfile
import time

import relia


class Daemon:
    def __init__(self, reliad, name):
        self.reliad = reliad
        self.folder = tempfile.mkdtemp(prefix="relia-python-")
        os.chmod(self.folder, 0o700)
        os.environ["XDG_RUNTIME_DIR"] = self.folder  # a user's reliad publishes in its relia/ folder
        self.name = name
        self.config = os.path.join(self.folder, "reliad.toml")
        with open(self.config, "w") as out:
            out.write('output_rate = 90\n[output]\nname = "%s"\n[realtime]\nenabled = false\n'
                      '[sources.replay]\ndriver = "replay"\n[roles.head]\nsource = "replay"\n'
                      '[roles.left_hand]\nsource = "replay"\n[roles.right_hand]\nsource = "replay"\n' % name)
        self.log = open(os.path.join(self.folder, "reliad.log"), "ab")
        self.process = None

    def start(self, reader):
        """Starts reliad and waits (10 s at most) until `reader` reads its first frame."""
        self.process = subprocess.Popen([self.reliad, "--config", self.config], stdout=self.log, stderr=self.log)
        until = time.monotonic() + 10
        while time.monotonic() < until:
            try:
                if reader.read() is not None:
                    return
            except (relia.NotFound, relia.DaemonDead):
                pass
            time.sleep(0.01)
        raise AssertionError("reliad published no frame within 10 s")

    def kill(self):
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
            self.process.wait()

    def close(self):
        self.kill()
        self.log.close()
        shutil.rmtree(self.folder, ignore_errors=True)
        try:
            os.unlink(os.path.join(relia.SYSTEM_DIR, self.name))  # root's reliad publishes there
        except OSError:
            pass
