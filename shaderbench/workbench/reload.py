"""Applying file changes: only what each change affects is redone.

A changed shader or include recompiles; a changed mesh file drops the mesh (and the
textures it brought); a changed texture file drops that texture (a model part's texture
alone, when it is one part's file); a changed manifest is
loaded again (retried while an editor's save is caught mid-way) and compared with the old
one section by section. A manifest that no longer loads is reported and the previous one
stays in effect.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from shaderbench.core.errors import ProjectError
from shaderbench.glsl.diagnostics import Diagnostic
from shaderbench.project import Manifest, load_manifest

if TYPE_CHECKING:
    from shaderbench.workbench.assets import Assets
    from shaderbench.workbench.compile import Compiler
    from shaderbench.workbench.session import Session
    from shaderbench.workbench.watch import ProjectWatcher

__all__ = ["ReloadReport", "Reloader", "load_manifest_retrying", "watched_files"]


@dataclass
class ReloadReport:
    """What one :meth:`Workbench.reload` did, for status lines and tests."""

    changed: set[Path] = field(default_factory=set)
    manifest: bool = False
    compiled: bool = False
    mesh: bool = False
    textures: set[str] = field(default_factory=set)
    errors: list[Diagnostic] = field(default_factory=list)


def load_manifest_retrying(path: Path, attempts: int = 5, delay: float = 0.01) -> Manifest:
    """load_manifest, retried while the file is missing or empty: an editor's atomic save
    (rename over the target) or truncate-then-write can be caught in the middle."""
    for _ in range(attempts - 1):
        try:
            return load_manifest(path)
        except ProjectError:
            if path.exists() and path.stat().st_size > 0:
                raise  # a real error in the file, not a save caught mid-way
            time.sleep(delay)
    return load_manifest(path)


def watched_files(session: Session, compiler: Compiler, assets: Assets) -> set[Path]:
    """Every file whose change affects the session (resolved): the manifest, the shaders
    and their includes, the mesh file, the texture files."""
    m = session.manifest
    files = {m.path}
    for p in [*compiler.stages.values(), *compiler.attempted.values()]:
        files.update(p.files)
    files.update((m.shaders.vertex, m.shaders.fragment))
    mesh_file = assets.mesh_file()
    if mesh_file is not None:
        files.add(mesh_file)
    for spec in m.textures.values():
        if spec.file is not None:
            files.add(spec.file)
    for name in m.textures:  # a "mesh:diffuse" sampler: every part's texture file
        files |= assets.texture_files(name)
    return {f.resolve() for f in files}


class Reloader:
    """Applies file changes to a session's parts."""

    def __init__(self, session: Session, compiler: Compiler, assets: Assets):
        self._session = session
        self._compiler = compiler
        self._assets = assets

    def reload(self, paths: Iterable[Path] | None = None) -> ReloadReport:
        """Apply the changes of ``paths`` (None: everything); see the module docstring."""
        report = ReloadReport()
        changed = None if paths is None else {Path(p).resolve() for p in paths}
        report.changed = changed or set()
        read = None
        if changed is not None:  # after a file event a save may be mid-way: read with retries
            from shaderbench.workbench.watch import read_text_retry

            read = read_text_retry
        recompile = changed is None
        manifest_path = self._session.manifest.path.resolve()
        if changed is None or manifest_path in changed:
            stages = self._reload_manifest(manifest_path, report, everything=changed is None)
            if stages is None:
                return report
            recompile |= stages
        if changed is not None:
            recompile |= self._file_changes(changed, report)
        if report.mesh:  # the mesh's own textures went with it
            textures = self._session.manifest.textures
            report.textures |= {n for n, spec in textures.items() if spec.from_mesh}
        if recompile:
            report.compiled = self._compiler.compile(read)
            if not report.compiled:
                report.errors.extend(d for d in self._compiler.diagnostics if d.is_error)
        return report

    def _reload_manifest(
        self, path: Path, report: ReloadReport, *, everything: bool
    ) -> bool | None:
        """Load the manifest again; whether the shaders' inputs changed (None: it does not
        load, the error is reported and the old manifest stays)."""
        s = self._session
        try:
            new = load_manifest_retrying(path)
        except ProjectError as exc:
            d = Diagnostic("error", str(exc), stage="manifest")  # it names the file
            report.errors.append(d)
            self._compiler.diagnostics = [d]
            return None
        old = s.manifest
        s.set_loaded(new)
        new = s.manifest
        report.manifest = True
        s.changed()
        if everything or old.mesh != new.mesh:
            self._assets.drop_mesh()
            report.mesh = True
        if old.textures != new.textures:
            self._assets.drop_textures()
            report.textures.update(new.textures)
        return (old.shaders, old.include_paths, old.defines) != (
            new.shaders,
            new.include_paths,
            new.defines,
        )

    def _file_changes(self, changed: set[Path], report: ReloadReport) -> bool:
        """Drop the mesh and textures whose files changed; whether a shader source did."""
        s, c = self._session, self._compiler
        sources = [*c.stages.values(), *c.attempted.values()]
        shader_files = {f.resolve() for p in sources for f in p.files}
        shader_files |= {f.resolve() for f in s.manifest.source_files()}
        mesh_file = self._assets.mesh_file()
        if mesh_file is not None and mesh_file.resolve() in changed:
            self._assets.drop_mesh()
            report.mesh = True
            s.changed()
        dropped = self._assets.drop_changed(changed)  # a part's texture alone, too
        if dropped:
            report.textures |= dropped
            s.changed()
        return bool(changed & shader_files)


class Watching:
    """The session's file watcher, started on demand; ``files()`` is the set to watch now.

    The watcher's observer thread only queues paths; :meth:`changed` hands them to the GL
    thread, which reloads and then :meth:`follow` s the files the project depends on now.
    """

    def __init__(self, files: Callable[[], set[Path]]):
        self._files = files
        self._watcher: ProjectWatcher | None = None
        self._following: set[Path] = set()  # the files the watcher was last given

    def start(self, on_change: Callable[[], None] | None) -> None:
        from shaderbench.workbench.watch import ProjectWatcher

        if self._watcher is None:
            self._following = self._files()
            watcher = ProjectWatcher(self._following, on_change=on_change)
            watcher.start()
            self._watcher = watcher
        else:  # already watching: follow the current set (a compile found new includes)
            self.follow()

    def changed(self, timeout: float) -> set[Path] | None:
        """The watched files that changed (None: not watching); see ProjectWatcher.poll."""
        return None if self._watcher is None else self._watcher.poll(timeout)

    def follow(self) -> None:
        """Watch the files the project depends on now (nothing to do when they are the
        same: a save that changed no #include, mesh or texture)."""
        if self._watcher is None:
            return
        files = self._files()
        if files != self._following:
            self._watcher.watch(files)
            self._following = files

    def pending_delay(self) -> float | None:
        return None if self._watcher is None else self._watcher.pending_delay()

    def stop(self) -> None:
        if self._watcher is not None:
            self._watcher.stop()
            self._watcher = None
            self._following = set()
