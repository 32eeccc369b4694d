"""The verification report: case catalogue, case sections, the surface and stellar sections,
figures and rendering; :func:`write_report` writes it."""

from sphverify.report.build import SECTIONS, write_report
from sphverify.report.cases import BAR_CASES, ReportCase, report_cases

__all__ = ["ReportCase", "BAR_CASES", "SECTIONS", "report_cases", "write_report"]
