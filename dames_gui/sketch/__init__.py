"""The sketch editor (issue 17): a mechanism drawn, dragged and analysed.

The sketch's document is the mechanism description (the plain dict of a ``*.toml``
file, docs/mechanism.md).  ``edits`` changes it, one gesture an edit; ``commands``
makes each gesture one undo step (the dict before and after); ``state`` keeps the
dict and rebuilds the document's model from it; ``drawing`` draws a description (the
sketch and the animation share it); ``canvas`` and ``tools`` turn the mouse into
edits; ``properties`` types exact values; ``page`` lays them out with the status line
and the problems.
"""
