// The study report's figures (imulab study writes report.html with this
// bundle inlined). Placeholder until the report lands: draws nothing.
import uPlot from "uplot";

(window as unknown as { imulabReport: { uPlot: typeof uPlot } }).imulabReport = { uPlot };
