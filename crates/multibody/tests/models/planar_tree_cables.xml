<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../templates/cables.dtd">
<cables default_cable_set="tree">
  <cable_set id="tree">
    <cable_ideal name="xz 1" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.8 0.3 0.9</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.1 0.05 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xz 2" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.8 -0.3 -0.9</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.1 0.05 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xz 3" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.4 0.2 0.9</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.1 0.05 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xz 4" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.4 -0.2 -0.9</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.1 0.05 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xz 5" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.6 0.8 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.1 0.05 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xz 6" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.6 -0.8 0.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.1 0.05 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="x slider a" attachment_reference="joint">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 0.0 0.5</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.2 0.0 0.1</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.1 0.0 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="x slider b" attachment_reference="joint">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>0.0 0.05 -0.1</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.05 0.0 -0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="yz 1" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.2 1.5 0.9</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.06 0.1 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="yz 2" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.8 1.5 -0.9</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.06 0.1 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="yz 3" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.2 -0.6 0.9</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.06 0.1 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="yz 4" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.8 -0.6 -0.9</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.06 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="yz 5" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 0.6 0.1</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.06 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="yz 6" attachment_reference="com">
      <properties>
        <force_min>2</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.2 0.6 -0.2</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.06 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xy slider a" attachment_reference="joint">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.6 1.9 0.3</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>0.1 0.05 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="xy slider b" attachment_reference="joint">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>2</link>
          <location>0.2 -0.1 0.1</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>-0.1 0.1 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="turret a" attachment_reference="com">
      <properties>
        <force_min>1</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>4</link>
          <location>0.2 -0.1 0.05</location>
        </attachment>
        <attachment>
          <link>5</link>
          <location>0.1 0.05 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="turret b" attachment_reference="com">
      <properties>
        <force_min>1</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.5 1.8 0.5</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.0 0.3 0.1</location>
        </attachment>
        <attachment>
          <link>5</link>
          <location>-0.05 0.1 0.01</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
