"""The question inbox: anomalies nobody answered at once, kept to be answered later.

* :mod:`~cip_bt.inbox.question`: :class:`Question`, one anomaly with its run's samples,
  D/epsilon, the revision, the policy and a snapshot of the world;
* :mod:`~cip_bt.inbox.box`: :class:`Inbox`, a graph's questions by id;
* :mod:`~cip_bt.inbox.files`: ``inbox.json`` and its arrays in the graph's folder;
* :mod:`~cip_bt.inbox.replay`: a question against the graph as it is now;
* :mod:`~cip_bt.inbox.grouping`: questions about the same situation, one answer for all;
* :mod:`~cip_bt.inbox.keeper`: :class:`QuestionKeeper`, a run recorded and its anomaly
  kept.

Answering them (restoring the snapshot, the graph edits) is the teaching's:
:mod:`cip_bt.teaching.later`.
"""

from cip_bt.errors import InboxError
from cip_bt.inbox.box import MAX_QUESTIONS, Inbox
from cip_bt.inbox.files import INBOX_FILE, INBOX_VERSION, load_inbox, save_inbox
from cip_bt.inbox.grouping import Group, Grouping, group_questions, same_situation
from cip_bt.inbox.keeper import QuestionKeeper
from cip_bt.inbox.question import STATUSES, Question, question_of, ratio_series
from cip_bt.inbox.replay import Replay, ReplayRobot, replay

__all__ = [
    "INBOX_FILE",
    "INBOX_VERSION",
    "MAX_QUESTIONS",
    "STATUSES",
    "Group",
    "Grouping",
    "Inbox",
    "InboxError",
    "Question",
    "QuestionKeeper",
    "Replay",
    "ReplayRobot",
    "group_questions",
    "load_inbox",
    "question_of",
    "ratio_series",
    "replay",
    "same_situation",
    "save_inbox",
]
