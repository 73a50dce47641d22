// Wi-Fi node configuration: the sensor node's identity, IMU and pin settings
// (sensor_node/src/config.h, one place for both), plus the network.
#ifndef BODYPAD_WIFI_CONFIG_H
#define BODYPAD_WIFI_CONFIG_H

#include "../../sensor_node/src/config.h"

#ifndef WIFI_SSID
#define WIFI_SSID ""
#endif
#ifndef WIFI_PASSWORD
#define WIFI_PASSWORD ""
#endif
// The host running `bodypad run udp://...`, as an IPv4 address.
#ifndef BODYPAD_HOST
#define BODYPAD_HOST "192.168.1.20"
#endif
#ifndef BODYPAD_UDP_PORT
#define BODYPAD_UDP_PORT 7770 // the udp:// source's usual port
#endif

#endif
