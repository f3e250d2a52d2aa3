"""The application around a run: running a scenario's methods and writing their outputs
(:mod:`~wiping.app.experiment`), output folders that are written as one set
(:mod:`~wiping.app.outputs`; its manifest :mod:`~wiping.app.manifest`, the folder checks
:mod:`~wiping.app.folders` and the folder's lock :mod:`~wiping.app.locks`), the observers a run
can be watched through (:mod:`~wiping.app.taps`: Rerun, video, MuJoCo's viewer) and the progress
bar (:mod:`~wiping.app.progress`)."""
