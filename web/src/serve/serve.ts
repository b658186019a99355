// The live view of `imulab serve`. Placeholder until the page lands.
import * as THREE from "three";
import uPlot from "uplot";

(window as unknown as { imulabServe: object }).imulabServe = { THREE, uPlot };
