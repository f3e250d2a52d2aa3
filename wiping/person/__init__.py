"""What the person and the task bring: the demonstration of the stroke
(:mod:`~wiping.person.demonstration`), the area-wiping paths (:mod:`~wiping.person.patterns`),
the person's tempo (:mod:`~wiping.person.tempo`) and the tutor who pushes the tool or points
(:mod:`~wiping.person.tutor`)."""
