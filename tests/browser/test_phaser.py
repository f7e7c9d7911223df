"""A real consumer: Phaser 3 (npm, tests/js) loads sprites.png + sprites.json as Aseprite.

The page is served from 127.0.0.1; it calls ``this.load.aseprite`` and
``this.anims.createFromAseprite``, then plays each animation and records the frames shown.
"""

from __future__ import annotations

import pytest
from browser.checks import check_phaser

pytestmark = pytest.mark.browser


def test_phaser_builds_one_animation_per_tag(browser, phaser_js, synthetic_export, tmp_path):
    check_phaser(browser, synthetic_export, phaser_js, tmp_path)
