"""A file in a server folder, chosen in the page: a text field with the file's name
(what Save writes, Load or Open reads) and a dropdown of the files there now, which
fills the field. Only names are taken, never paths, so the page stays in its folder."""

from __future__ import annotations

from pathlib import Path

NONE = "(none)"


class FilePicker:
    def __init__(self, gui, folder: Path, pattern: str, text_label: str, list_label: str, hint: str,
                 initial: str = "", pick_newest: bool = False):
        self.folder = Path(folder)
        self.pattern = pattern
        names = self.names()
        if not initial and names:
            initial = names[-1] if pick_newest else names[0]
        self.text = gui.add_text(text_label, initial_value=initial, hint=hint)
        options = names or [NONE]
        self.choice = gui.add_dropdown(list_label, options=options, initial_value=options[-1] if pick_newest else options[0])
        self.choice.on_update(lambda _: self._picked())

    def names(self) -> list[str]:
        return sorted(p.name for p in self.folder.glob(self.pattern)) if self.folder.is_dir() else []

    @property
    def path(self) -> Path:
        return self.folder / Path(self.text.value).name

    @property
    def name(self) -> str:
        return Path(self.text.value).name

    @name.setter
    def name(self, value: str) -> None:
        self.text.value = value

    def refresh(self) -> None:
        """Offer the files now in the folder."""
        options = self.names() or [NONE]
        if tuple(options) != tuple(self.choice.options):
            self.choice.options = options

    def _picked(self) -> None:
        if self.choice.value != NONE:
            self.text.value = self.choice.value
