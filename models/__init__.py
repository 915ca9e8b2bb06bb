"""Bundled MJCF models (package data); see invpend_mj.model.bundled."""
