"""
Salvage a run whose writer was killed (SIGKILL, power loss).

Such a run is an MCAP file without summary or index.  Every complete chunk before the break is
read sequentially (CRC-checked) and written, with schemas, channels and metadata, into a new,
complete run directory.

The new run is written next to ``output`` under a temporary name and moved into place only
when it is complete, so a failure (a full disk, an interrupt) leaves nothing half-made.
"""

from dataclasses import dataclass
import itertools
import os
from pathlib import Path
import shutil

from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from .reader import find_mcap, RunFileError
from .writer import check_run_dir, os_error_reason, RunWriteError, RunWriter


@dataclass
class RecoverReport:
    """What :func:`recover` salvaged."""

    source: Path
    output: Path
    messages: int
    per_topic: dict
    complete: bool      # the source was a complete file (nothing was lost)
    reason: str         # why reading stopped, if it stopped early


def _readable(records):
    """
    Yield the records up to the first one that cannot be read, then ``(None, reason)``.

    A truncated or corrupt file makes the mcap reader raise whatever its parser meets
    (``EndOfFile``, ``struct.error``, a CRC or decompression error...): each ends the readable
    part, none is a failure of the salvage.
    """
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except Exception as exc:  # noqa: BLE001 - any parse error ends the readable part
            yield None, f'{type(exc).__name__}: {exc}'
            return
        yield record, ''


def recover(source, output, overwrite: bool = False) -> RecoverReport:
    """
    Copy every readable message of ``source`` (run dir or .mcap) into a new run ``output``.

    Raises :class:`RunFileError` if ``source`` is not MCAP at all, ValueError if ``output``
    holds a run and not ``overwrite``, :class:`RunWriteError` if the copy cannot be written (a
    full disk); in each case nothing is left behind and ``source`` is untouched.
    """
    mcap_path = find_mcap(source)
    output = Path(output)
    check_run_dir(output, overwrite)
    schemas, channels, counts = {}, {}, {}
    reason = ''
    staging = output.parent / f'.{output.name}.recovering-{os.getpid()}'
    shutil.rmtree(staging, ignore_errors=True)
    try:
        with open(mcap_path, 'rb') as stream:
            records = _readable(StreamReader(stream, validate_crcs=True).records)
            first, reason = next(records, (None, 'EndOfFile: empty file'))
            if first is None:                     # not even the header: is this MCAP at all?
                raise RunFileError(f'{str(mcap_path)!r}: not an MCAP file ({reason})')
            with RunWriter(staging / output.name) as writer:
                for record, reason in itertools.chain([(first, '')], records):
                    if isinstance(record, Schema):
                        schemas[record.id] = record.name
                    elif isinstance(record, Channel):
                        channels[record.id] = (record.topic, record.schema_id)
                    elif isinstance(record, Metadata):
                        writer.add_metadata(record.name, dict(record.metadata))
                    elif isinstance(record, Message):
                        if record.channel_id not in channels or \
                                channels[record.channel_id][1] not in schemas:
                            reason = (f'message on unknown channel {record.channel_id} '
                                      '(corrupt file)')
                            break
                        topic, schema_id = channels[record.channel_id]
                        writer.write(topic, schemas[schema_id], record.log_time, record.data,
                                     record.publish_time)
                        counts[topic] = counts.get(topic, 0) + 1
        _move_into_place(staging / output.name, output)
    except RunWriteError as exc:               # the staging copy: its own salvage hint is moot
        raise RunWriteError(
            f'cannot write the recovered run {output}: {os_error_reason(exc)}; nothing was kept, '
            f'{mcap_path} is as it was: make room, then run recover again',
            errno=exc.errno, strerror=exc.strerror, filename=str(output), run_dir=output,
            bytes_written=exc.bytes_written) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return RecoverReport(Path(mcap_path), output, sum(counts.values()), counts, not reason,
                         reason)


def _move_into_place(new: Path, output: Path) -> None:
    """Replace the run in ``output`` (its .mcap and metadata.yaml) by the one in ``new``."""
    output.mkdir(parents=True, exist_ok=True)
    for old in [output / 'metadata.yaml', *output.glob('*.mcap')]:
        old.unlink(missing_ok=True)
    for f in new.iterdir():
        os.replace(f, output / f.name)
