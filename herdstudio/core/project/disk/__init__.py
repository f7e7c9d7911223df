"""The project on disk: the project folder (``io``), atomic writes, bounded reads
(``safefile``), the folder's files, the lock and photo reading."""
